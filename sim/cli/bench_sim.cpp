// `alma bench sim [--json]`: steps per second and real-time factor of the Bullet world for ALMA C standing under
// joint PD (the joint driver's law (2.19)) next to a door, without and with robot-door contact.
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "alma/cli/registry.hpp"
#include "alma/joint_driver/joint_law.hpp"
#include "alma/sim/world.hpp"

namespace {

struct Case {
  std::string name;
  double steps_per_s = 0.0, real_time_factor = 0.0, contact_points = 0.0;
};

// Standing gains: stiff legs, softer arm (the light wrist links bound Kd at 1 kHz).
void Gains(const alma::sim::World& w, alma::joint_driver::JointTarget& t) {
  for (int j = 0; j < w.nj(); ++j) {
    const std::string& n = w.JointNames()[j];
    const bool leg = n.rfind("ARM_", 0) != 0, big_arm = n == "ARM_SH_FLE" || n == "ARM_EL_FLE";
    t.kp[j] = leg ? 400.0 : (big_arm ? 300.0 : 10.0);
    t.kd[j] = leg ? 10.0 : (big_arm ? 5.0 : 0.05);
  }
}

Case Run(const std::string& name, const alma::sim::WorldConfig& config, int steps) {
  alma::sim::World w(config);
  const int n = w.nj();
  alma::joint_driver::JointLawConfig lc;
  lc.tau_max.resize(n);
  lc.qd_max.resize(n);
  for (int j = 0; j < n; ++j) {
    lc.tau_max[j] = w.Robot().Joint(j).effort > 0 ? w.Robot().Joint(j).effort : 1e3;
    lc.qd_max[j] = w.Robot().Joint(j).velocity > 0 ? w.Robot().Joint(j).velocity : 1e3;
  }
  lc.kd_damping = Eigen::VectorXd::Constant(n, 2.0);
  alma::joint_driver::JointLaw law(lc);
  alma::joint_driver::JointTarget target(n);
  target.SetMode(alma::joint_driver::JointMode::kActive);
  target.q_des = w.EncoderQ();
  Gains(w, target);
  Eigen::VectorXd tau(n);
  std::vector<std::uint16_t> faults(n);
  auto step = [&] {
    law.Compute(target, w.EncoderQ(), w.EncoderQd(), tau, faults.data());
    w.SetJointTorques(tau);
    w.Step();
  };
  for (int i = 0; i < 500; ++i) step();  // settle on the ground (and against the door)
  const int door = w.NumObjects() > 0 ? 0 : -1;
  long contacts = 0, samples = 0;
  // Wall-clock time of `steps` steps in 5 chunks; the fastest chunk rate is reported (this machine is shared:
  // the fastest chunk is the least disturbed one).
  const int chunks = 5, per_chunk = std::max(1, steps / chunks);
  double best = 1e300;
  for (int c = 0; c < chunks; ++c) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < per_chunk; ++i) step();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (door >= 0) contacts += w.ContactPoints(door), ++samples;
  }
  Case c;
  c.name = name;
  c.steps_per_s = per_chunk / best;
  c.real_time_factor = per_chunk * config.dt / best;
  c.contact_points = samples > 0 ? static_cast<double>(contacts) / samples : 0.0;
  return c;
}

void AddBenchSim(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("sim", "Bullet world speed: ALMA C standing next to a door, with and without contact");
  auto json = std::make_shared<bool>(false);
  auto steps = std::make_shared<int>(10000);
  auto world = std::make_shared<std::string>(alma::sim::SourceDir() + "/config/worlds/alma_c_door.yaml");
  cmd->add_flag("--json", *json, "print one JSON object: {\"cases\": [{name, steps_per_s, real_time_factor}]}");
  cmd->add_option("--steps", *steps, "timed steps per case (after 500 settling steps), in 5 chunks; the fastest chunk counts")->check(CLI::PositiveNumber);
  cmd->add_option("--world", *world, "world file with ALMA C and a door as its first object")->check(CLI::ExistingFile);
  cmd->callback([json, steps, world] {
    alma::sim::WorldConfig free = alma::sim::LoadWorldConfig(*world);
    if (free.doors.empty()) {
      std::cerr << "alma bench sim: " << *world << " has no door\n";
      throw alma::cli::ExitCode(2);
    }
    // Contact case: the door's spring presses the panel against the robot's front.
    alma::sim::WorldConfig contact = free;
    alma::sim::DoorSpec& d = contact.doors[0];
    d.hinge_pose.translation() = Eigen::Vector3d(0.5, 0.45, 0.0);  // panel sweeps onto the front legs
    d.rest_angle = -0.6;
    d.initial_angle = 0.0;
    d.lower = -0.8;
    d.stiffness = 20.0;
    std::vector<Case> cases = {Run("alma_c_door_no_contact", free, *steps),
                               Run("alma_c_door_contact", contact, *steps)};
    if (*json) {
      nlohmann::json out;
      out["cases"] = nlohmann::json::array();
      for (const auto& c : cases) {
        out["cases"].push_back({{"name", c.name}, {"steps_per_s", c.steps_per_s}, {"real_time_factor", c.real_time_factor}});
      }
      std::cout << out.dump() << std::endl;
    } else {
      for (const auto& c : cases) {
        std::cout << c.name << ": " << c.steps_per_s << " steps/s, real-time factor " << c.real_time_factor
                  << " (door contact points " << c.contact_points << ")\n";
      }
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchSim);

}  // namespace
