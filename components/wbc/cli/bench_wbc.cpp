// `alma bench wbc [--json]`: whole-body-controller cycle on ALMA C for a door push with the arm end-effector
// (EE in manipulation contact with a time-varying planned force, moving arm and base references, diagonal
// trot phases), hierarchical and weighted modes. Reports the QP time and the WBC cycle time (model algorithms,
// task assembly, QP, torques), and the base state estimator's update on the same measurement (kinematics +
// Kalman filter, components/estimator): "cycle_us" is estimator plus WBC, the control cycle of the 1 kHz loop.
#include "alma/cli/registry.hpp"
#include "realtime.hpp"
#include "alma/model/algorithms.hpp"
#include "alma/wbc/whole_body_controller.hpp"
#include "wbc_paths.hpp"

#include "alma/estimator/state_estimator.hpp"

#include <nlohmann/json.hpp>
#include <chrono>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>


namespace alma::wbc {
namespace {

nlohmann::json Stats(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  std::sort(v.begin(), v.end());
  const auto at = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))]; };
  return {{"median", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}};
}

Eigen::VectorXd StandingQ(const model::Model& m) {
  Eigen::VectorXd q = m.Neutral();
  const auto set = [&](const char* name, double value) { q(7 + m.JointIndex(name)) = value; };
  set("LF_HFE", 0.6), set("LF_KFE", -1.2), set("RF_HFE", 0.6), set("RF_KFE", -1.2);
  set("LH_HFE", -0.6), set("LH_KFE", 1.2), set("RH_HFE", -0.6), set("RH_KFE", 1.2);
  set("ARM_SH_FLE", 0.5), set("ARM_EL_FLE", -1.0);
  model::Data<double> d(m);
  model::ForwardKinematics(m, d, q);
  double zmin = 1e9;
  for (const char* foot : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) {
    zmin = std::min(zmin, d.frame_position[m.FrameIndex(foot)].z());
  }
  q(2) -= zmin;
  return q;
}

void AddBenchWbc(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("wbc", "Whole-body controller cycle time on an ALMA C door push (arm EE)");
  static bool json = false;
  static int cycles = 3000;
  static std::string urdf = cli::DefaultUrdf();
  static bool trot = true;
  cmd->add_flag("--json", json, "print JSON");
  cmd->add_option("--cycles", cycles, "control cycles per mode (1 kHz)")->check(CLI::Range(10, 1000000));
  cmd->add_option("--urdf", urdf, "robot URDF")->check(CLI::ExistingFile);
  cmd->add_option("--trot", trot, "alternate diagonal swing phases (0.3 s) during the push");
  static bool realtime = true;
  cmd->add_option("--realtime", realtime, "measure under SCHED_FIFO 50 if permitted (true|false)");
  cmd->callback([] {
    const model::Model m = model::Model::FromUrdfFile(urdf);
    const Eigen::VectorXd q0 = StandingQ(m);
    nlohmann::json modes = nlohmann::json::array();
    const std::string scheduler = realtime ? cli::TryRealtime() : std::string("other");
    for (const HqpMode mode : {HqpMode::Hierarchical, HqpMode::Weighted}) {
      WbcConfig config;
      config.mode = mode;
      WholeBodyController wbc(m, config);
      WbcCommand command = wbc.MakeCommand();
      WbcReference r = wbc.MakeReference();
      model::Data<double> d(m);
      std::mt19937 rng(7);
      std::normal_distribution<double> noise(0.0, 1.0);
      std::vector<double> qp_us, cycle_us, wbc_us, estimator_us;
      estimator::EstimatorParameters ep;
      ep.convergence_updates = 0;
      estimator::StateEstimator est(std::make_shared<const model::Model>(m), ep);
      estimator::ImuSample imu;
      estimator::JointSample joints;
      std::vector<int> iterations;
      int ok = 0, not_ok = 0;
      std::map<std::string, int> failures;
      int ee = -1;
      for (int c = 0; c < wbc.num_contacts(); ++c) {
        if (wbc.contact_frames()[c] == "ARM_EE") ee = c;
      }
      Eigen::VectorXd q = q0, v = Eigen::VectorXd::Zero(m.nv());
      model::ForwardKinematics(m, d, q0);
      // A 1 kHz loop (absolute wake-ups): also keeps SCHED_FIFO below the kernel's RT throttling budget.
      timespec next{};
      clock_gettime(CLOCK_MONOTONIC, &next);
      for (int k = 0; k < cycles; ++k) {
        next.tv_nsec += 1000000;
        if (next.tv_nsec >= 1000000000) {
          next.tv_nsec -= 1000000000;
          ++next.tv_sec;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        const double t = 1e-3 * k;
        // Plan at time t: base sways, the arm pushes (shoulder/elbow move), the EE force follows the door.
        r.base_position = q0.head<3>() + Eigen::Vector3d(0.02 * std::sin(2.0 * t), 0.01 * std::sin(3.0 * t), 0.0);
        r.base_linear_velocity = Eigen::Vector3d(0.04 * std::cos(2.0 * t), 0.03 * std::cos(3.0 * t), 0.0);
        r.base_orientation = Eigen::Quaterniond(q0(6), q0(3), q0(4), q0(5));
        r.q_j = q0.tail(m.nj());
        r.q_j(m.JointIndex("ARM_SH_FLE")) += 0.2 * std::sin(t);
        r.q_j(m.JointIndex("ARM_EL_FLE")) += 0.3 * std::sin(t);
        r.qd_j.setZero();
        r.qd_j(m.JointIndex("ARM_SH_FLE")) = 0.2 * std::cos(t);
        r.qd_j(m.JointIndex("ARM_EL_FLE")) = 0.3 * std::cos(t);
        const int phase = trot ? (k / 300) % 3 : 0;  // 0: all stance, 1: LF+RH swing, 2: RF+LH swing
        for (int c = 0; c < wbc.num_contacts(); ++c) {
          const std::string& name = wbc.contact_frames()[c];
          const bool foot = name.find("_FOOT") != std::string::npos;
          ContactMode mode_c = foot ? ContactMode::Stance : ContactMode::Free;
          if (foot && phase == 1 && (name == "LF_FOOT" || name == "RH_FOOT")) mode_c = ContactMode::Free;
          if (foot && phase == 2 && (name == "RF_FOOT" || name == "LH_FOOT")) mode_c = ContactMode::Free;
          if (c == ee) mode_c = ContactMode::Manipulation;
          r.contact_mode[c] = mode_c;
          const Eigen::Vector3d p = d.frame_position[m.FrameIndex(name)];
          r.contact_position.col(c) = p + Eigen::Vector3d(0, 0, mode_c == ContactMode::Free ? 0.08 : 0.0);
          r.contact_force.col(c).setZero();
          if (mode_c == ContactMode::Stance) r.contact_force.col(c).z() = m.total_mass() * 9.81 / 4.0;
        }
        r.contact_force.col(ee) = Eigen::Vector3d(-15.0 - 10.0 * std::sin(t), 3.0 * std::cos(t), 0.0);
        // Measured state: the plan plus tracking errors.
        q = q0;
        for (int i = 0; i < 3; ++i) q(i) += 0.005 * noise(rng);
        for (int j = 0; j < m.nj(); ++j) q(7 + j) = r.q_j(j) + 0.01 * noise(rng);
        for (int i = 0; i < m.nv(); ++i) v(i) = 0.05 * noise(rng);
        // Estimator on the same measurement: IMU orientation and rate, joints, stance flags of the phase.
        imu.orientation = Eigen::Quaterniond(q(6), q(3), q(4), q(5)).normalized();
        imu.angular_velocity = v.segment<3>(3);
        joints.q = q.tail<18>();
        joints.qd = v.tail<18>();
        std::array<bool, estimator::kNumFeet> stance{{phase != 1, phase != 2, phase != 2, phase != 1}};
        const auto e0 = std::chrono::steady_clock::now();
        est.Update(imu, joints, stance, 1e-3);
        const double e_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - e0).count();
        const WbcStatus st = wbc.Update(q, v, r, command);
        estimator_us.push_back(e_us);
        if (st == WbcStatus::Ok) {
          ++ok;
          qp_us.push_back(wbc.timing().qp_us);
          wbc_us.push_back(wbc.timing().total_us);
          cycle_us.push_back(wbc.timing().total_us + e_us);
          iterations.push_back(wbc.hqp().result().iterations);
        } else {
          ++not_ok;
          const auto& hr = wbc.hqp().result();
          failures[std::string(ToString(hr.status)) + "@level" + std::to_string(hr.failed_level)] += 1;
          if (st == WbcStatus::Fault) wbc.Reset();
        }
      }
      std::vector<double> its(iterations.begin(), iterations.end());
      modes.push_back({{"name", mode == HqpMode::Hierarchical ? "hierarchical" : "weighted"},
                       {"variables", wbc.num_variables()},
                       {"largest_level_qp", wbc.hqp().result().variables},
                       {"qp_us", Stats(qp_us)},
                       {"cycle_us", Stats(cycle_us)},
                       {"wbc_us", Stats(wbc_us)},
                       {"estimator_us", Stats(estimator_us)},
                       {"qp_iterations", Stats(its)},
                       {"cycles", cycles},
                       {"ok", ok},
                       {"failed", not_ok},
                       {"failures", failures}});
    }
    if (realtime) cli::LeaveRealtime();
    const nlohmann::json out = {{"benchmark", "wbc"}, {"scheduler", scheduler}, {"scenario", trot ? "door_push_arm_ee_trot" : "door_push_arm_ee"},
                                {"modes", modes}, {"target", {{"qp_median_us", 200}, {"qp_max_us", 1000}}}};
    if (json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    for (const auto& md : modes) {
      std::printf("%-13s vars %d  qp median %.1f p99 %.1f max %.1f us  cycle median %.1f p99 %.1f max %.1f us  "
                  "ok %d failed %d\n",
                  md["name"].get<std::string>().c_str(), md["variables"].get<int>(),
                  md["qp_us"]["median"].get<double>(), md["qp_us"]["p99"].get<double>(),
                  md["qp_us"]["max"].get<double>(), md["cycle_us"]["median"].get<double>(),
                  md["cycle_us"]["p99"].get<double>(), md["cycle_us"]["max"].get<double>(), md["ok"].get<int>(),
                  md["failed"].get<int>());
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchWbc);

}  // namespace
}  // namespace alma::wbc
