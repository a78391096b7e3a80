// `alma model info <urdf>` and `alma model check <urdf>` (see docs/robot.md).
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "alma/cli/data_path.hpp"
#include "alma/cli/registry.hpp"
#include "alma/model/model.hpp"
#include "bullet_check.hpp"

namespace alma::model {
namespace {

std::string Num(double x, int precision = 3) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::fixed << std::setprecision(precision) << x;
  return os.str();
}

void PrintInfo(const Model& m, const std::vector<std::string>& contacts, std::ostream& os) {
  os << "robot: " << m.name() << " (" << m.source() << ")\n";
  os << "base: " << (m.floating_base() ? "floating (6-DoF free joint)" : "fixed") << ", root link '"
     << m.bodies()[0].name << "'\n";
  os << "dofs: nq " << m.nq() << ", nv " << m.nv() << ", actuated joints " << m.nj() << "\n";
  os << "total mass: " << Num(m.total_mass()) << " kg\n";
  os << "tree (moving bodies; fixed links merged, kept as frames):\n";
  for (int i = 0; i < m.num_bodies(); ++i) {
    const Body& b = m.bodies()[i];
    const int depth = static_cast<int>(m.Support(i).size());
    os << std::string(2 + 2 * depth, ' ');
    if (i == 0) {
      os << b.name << (m.floating_base() ? " [floating base]" : " [fixed]");
    } else {
      os << b.joint_name << " [" << (b.type == JointType::kRevolute ? "revolute" : "prismatic") << "] -> " << b.name;
    }
    os << "  " << Num(b.mass) << " kg";
    std::string fixed;
    for (const auto& f : m.frames()) {
      if (f.body == i && f.name != b.name) fixed += (fixed.empty() ? "" : " ") + f.name;
    }
    if (!fixed.empty()) os << "  frames: " << fixed;
    os << "\n";
  }
  os << "joint limits (position [rad or m], velocity, effort):\n";
  for (int j = 0; j < m.nj(); ++j) {
    os << "  " << std::left << std::setw(24) << m.joint_names()[j] << std::right << " [" << std::setw(7)
       << Num(m.lower_position_limit()[j]) << ", " << std::setw(7) << Num(m.upper_position_limit()[j]) << "]  "
       << std::setw(6) << Num(m.velocity_limit()[j], 2) << "  " << std::setw(6) << Num(m.effort_limit()[j], 1)
       << "\n";
  }
  os << "contact frames (" << contacts.size() << "):";
  for (const auto& c : contacts) os << " " << c;
  os << "\n";
  for (const auto& c : contacts) {
    const Frame& f = m.frames()[m.FrameIndex(c)];
    os << "  " << std::left << std::setw(12) << c << std::right << " on body '" << m.bodies()[f.body].name
       << "' at [" << Num(f.translation.x(), 4) << ", " << Num(f.translation.y(), 4) << ", "
       << Num(f.translation.z(), 4) << "]\n";
  }
}

void AddModelCommands(CLI::App& app) {
  auto* model = app.add_subcommand("model", "Robot model: inspect a URDF, cross-check our dynamics against Bullet");
  model->require_subcommand(1);

  struct InfoArgs {
    std::string urdf;
    std::string contacts;
    bool fixed_base = false;
  };
  auto info_args = std::make_shared<InfoArgs>();
  auto* info = model->add_subcommand("info", "Print the tree, DoFs, total mass, joint limits and contact frames");
  info->add_option("urdf", info_args->urdf, "URDF file")->required()->transform(alma::cli::DataPath());
  info->add_option("--contacts", info_args->contacts,
                   "Comma-separated contact frames (default: frames ending in _FOOT, _EE, _ELBOW)");
  info->add_flag("--fixed-base", info_args->fixed_base, "Weld the root link to the world");
  info->callback([info_args]() {
    try {
      ModelOptions o;
      o.floating_base = !info_args->fixed_base;
      const Model m = Model::FromUrdfFile(info_args->urdf, o);
      std::vector<std::string> contacts;
      if (info_args->contacts.empty()) {
        contacts = DefaultContactFrames(m);
      } else {
        std::stringstream ss(info_args->contacts);
        for (std::string item; std::getline(ss, item, ',');) {
          if (!item.empty()) contacts.push_back(item);
        }
        for (const auto& c : contacts) m.FrameIndex(c);  // throws naming the frame and the file
      }
      PrintInfo(m, contacts, std::cout);
    } catch (const std::exception& e) {
      std::cerr << "alma model info: error: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
  });

  struct CheckArgs {
    std::string urdf;
    int samples = 300;
    double tolerance = 1e-6;
    unsigned seed = 1;
    bool json = false;
    bool fixed_base = false;
  };
  auto check_args = std::make_shared<CheckArgs>();
  auto* check = model->add_subcommand(
      "check", "Cross-check M, b, forward dynamics, frame poses, CoM and CMM against Bullet on random states");
  check->add_option("urdf", check_args->urdf, "URDF file")->required()->transform(alma::cli::DataPath());
  check->add_option("--samples", check_args->samples, "Random states (within the joint limits)")
      ->check(CLI::PositiveNumber);
  check->add_option("--tolerance", check_args->tolerance, "Worst relative error allowed");
  check->add_option("--seed", check_args->seed, "Random seed");
  check->add_flag("--json", check_args->json, "Print JSON");
  check->add_flag("--fixed-base", check_args->fixed_base, "Weld the root link to the world");
  check->callback([check_args]() {
    BulletCheckResult r;
    try {
      BulletCheckOptions o;
      o.samples = check_args->samples;
      o.tolerance = check_args->tolerance;
      o.seed = check_args->seed;
      o.floating_base = !check_args->fixed_base;
      r = CheckAgainstBullet(check_args->urdf, o);
    } catch (const std::exception& e) {
      std::cerr << "alma model check: error: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    if (check_args->json) {
      nlohmann::json j;
      j["urdf"] = check_args->urdf;
      j["samples"] = r.samples;
      j["nq"] = r.nq;
      j["nv"] = r.nv;
      j["tolerance"] = r.tolerance;
      j["worst_relative_error"] = {{"mass_matrix", r.mass_matrix},         {"nonlinear_effects", r.nonlinear_effects},
                                   {"forward_dynamics", r.forward_dynamics}, {"frame_position", r.frame_position},
                                   {"frame_rotation", r.frame_rotation},   {"center_of_mass", r.center_of_mass},
                                   {"cmm", r.cmm}};
      j["worst_frame"] = r.worst_frame;
      j["passed"] = r.passed;
      std::cout << j.dump(2) << "\n";
    } else {
      auto line = [&](const char* what, double e) {
        std::cout << "  " << std::left << std::setw(34) << what << std::right << std::scientific
                  << std::setprecision(2) << e << (e <= r.tolerance ? "" : "  ABOVE TOLERANCE") << "\n";
      };
      std::cout << "alma model check " << check_args->urdf << ": " << r.samples
                << " random states within the joint limits, against Bullet btMultiBody (nq " << r.nq << ", nv "
                << r.nv << ")\n";
      std::cout << "worst relative errors:\n";
      line("mass matrix M(q)", r.mass_matrix);
      line("nonlinear effects b(q, v)", r.nonlinear_effects);
      line("forward dynamics vdot", r.forward_dynamics);
      line("frame positions r_IF", r.frame_position);
      line("frame rotations R_IF", r.frame_rotation);
      line("centre of mass r_IG", r.center_of_mass);
      line("CMM h = A(q) v vs link momenta", r.cmm);
      std::cout << "worst frame: " << r.worst_frame << "\n";
      std::cout << (r.passed ? "PASS" : "FAIL") << " (tolerance " << std::scientific << std::setprecision(1)
                << r.tolerance << ")\n";
    }
    if (!r.passed) throw cli::ExitCode(1);
  });
}

ALMA_CLI_COMMAND("", AddModelCommands);

}  // namespace
}  // namespace alma::model
