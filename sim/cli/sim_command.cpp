// `alma sim <world.yaml>`: runs a world on its own (sim component + joint driver with backend: sim, composed in
// this process), real time by default or in lockstep, until Ctrl-C or --duration. Also registers the `sim`
// component type for launch files.
#include <iostream>
#include <memory>

#include "alma/cli/data_path.hpp"
#include "alma/cli/registry.hpp"
#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/sim/sim_component.hpp"

ALMA_REGISTER_COMPONENT(alma::sim::SimComponent, "sim",
                        "Bullet simulator: world YAML, 1 kHz, SimClock, truth topics, sensors for the joint driver");

namespace {

void AddSim(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("sim", "Run a simulated world (Bullet) with the joint driver (backend: sim)");
  struct Options {
    std::string world;
    bool lockstep = false, no_driver = false, quiet = false;
    double duration = 0.0, rtf = 1.0;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("world", o->world, "world YAML (docs/sim.md)")->required()->transform(alma::cli::DataPath())->check(CLI::ExistingFile);
  cmd->add_flag("--lockstep", o->lockstep, "step only when the joint driver answered (as fast as possible)");
  cmd->add_option("--duration", o->duration, "simulated seconds to run (0: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--rtf", o->rtf, "real-time mode: target real-time factor")->check(CLI::PositiveNumber);
  cmd->add_flag("--no-driver", o->no_driver, "do not start the joint driver (real-time mode only: zero torques)");
  cmd->add_flag("--quiet", o->quiet, "no summary");
  cmd->callback([o] {
    if (o->lockstep && o->no_driver) {
      std::cerr << "alma sim: --lockstep needs the joint driver (it answers every step)\n";
      throw alma::cli::ExitCode(2);
    }
    alma::sim::WorldConfig config;
    try {
      config = alma::sim::LoadWorldConfig(o->world);  // validate before starting anything
    } catch (const std::exception& e) {
      std::cerr << "alma sim: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
    alma::runtime::BlockTerminationSignals();
    alma::runtime::Participant participant("alma_sim");
    alma::runtime::ComponentHost host(participant);
    YAML::Node sim_params;
    sim_params["world"] = o->world;
    sim_params["mode"] = o->lockstep ? "lockstep" : "realtime";
    sim_params["real_time_factor"] = o->rtf;
    sim_params["duration_s"] = o->duration;
    auto sim = std::make_unique<alma::sim::SimComponent>(alma::runtime::ComponentContext{"sim", "sim", &participant});
    alma::sim::SimComponent* sim_ptr = sim.get();
    host.Add(std::move(sim), sim_params, "<alma sim>");
    if (!o->no_driver) {
      YAML::Node driver_params;
      driver_params["urdf"] = config.urdf;
      host.Add(std::make_unique<alma::joint_driver::JointDriverComponent>(
                   alma::runtime::ComponentContext{"joint_driver", "joint_driver", &participant}),
               driver_params, "<alma sim>");
    }
    host.Start();
    int signal = 0;
    while (signal == 0 && !host.AllStopped() && !(o->duration > 0.0 && sim_ptr->Finished())) {
      signal = alma::runtime::WaitForTerminationSignal(100);
    }
    const std::uint64_t steps = sim_ptr->Steps();
    const double rtf = sim_ptr->RealTimeFactor();
    host.RequestStop();
    host.Join();
    if (!o->quiet) {
      std::cout << "alma sim: " << steps << " steps (" << steps * config.dt << " s simulated), real-time factor "
                << rtf << (o->lockstep ? " (lockstep)" : "") << "\n";
    }
    if (host.AnyFailed()) throw alma::cli::ExitCode(1);
  });
}

ALMA_CLI_COMMAND("", AddSim);

}  // namespace
