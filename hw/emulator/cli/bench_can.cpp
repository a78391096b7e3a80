// `alma bench can [--json]`: worst-case load of every bus of the CAN config at its cycle rate (one COMMAND and
// one STATUS per actuator, worst-case bit stuffing) and the measured joint-driver cycle (backend: can, paced at
// 1 kHz) against the standalone actuator emulator over the user-space bus: from closing the STATUS set to the last
// COMMAND sent, including the law, the checks and the JointState/Imu publication.
//   {"buses": [{"name": .., "load": ..}], "cycle_us": {"median": .., "max": ..}}
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "alma/can/config.hpp"
#include "alma/cli/registry.hpp"
#include "alma/emulator/emulator.hpp"
#include "alma/joint_driver/can_backend.hpp"
#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/paths/data_dir.hpp"

namespace {

void AddBenchCan(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("can", "CAN bus load per bus and the CAN joint-driver cycle against the emulator");
  struct Options {
    bool json = false;
    int cycles = 3000;
    std::string config = alma::paths::ResolveDataPath("config/hw/alma_c_can.yaml");
    std::string urdf = alma::paths::ResolveDataPath("config/robot/alma_c.urdf");
  };
  auto o = std::make_shared<Options>();
  cmd->add_flag("--json", o->json, "print {\"buses\": [{name, load}], \"cycle_us\": {median, max}}");
  cmd->add_option("--cycles", o->cycles, "timed driver cycles at 1 kHz")->check(CLI::PositiveNumber);
  cmd->add_option("--config", o->config, "CAN bus/actuator config")->check(CLI::ExistingFile);
  cmd->add_option("--urdf", o->urdf, "robot URDF (joint limits)")->check(CLI::ExistingFile);
  cmd->callback([o] {
    namespace rt = alma::runtime;
    alma::can::CanConfig config;
    try {
      config = alma::can::LoadCanConfig(o->config);
    } catch (const std::exception& e) {
      std::cerr << "alma bench can: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
    const auto loads = alma::can::ComputeBusLoad(config);
    std::vector<double> us;
    try {
      const std::string prefix = "bench" + std::to_string(::getpid()) + "/";
      alma::emulator::EmulatorOptions eo;
      eo.user_prefix = prefix;
      alma::emulator::Emulator emu(config, eo);
      emu.Start();
      rt::Participant p("alma_bench_can");
      alma::joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
      YAML::Node dp;
      dp["backend"] = "can";
      dp["urdf"] = o->urdf;
      dp["command_timeout_s"] = 0.0;
      dp["rate_hz"] = config.cycle_hz;
      dp["can"]["config"] = o->config;
      dp["can"]["user_prefix"] = prefix;
      dp["can"]["imu_topic"] = "";
      dp["can"]["max_missed"] = 100;  // this bench measures time, a late reply is not a fault here
      if (!driver.Configure(dp, o->config) || !driver.Activate()) throw std::runtime_error(driver.LastError());
      rt::Publisher<alma::msg::JointCommand> pub(p, "/alma/joint_command", rt::QosProfile::kCommand);
      alma::msg::JointCommand c{};
      for (size_t j = 0; j < alma::msg::NUM_JOINTS; ++j) {
        c.mode()[j] = alma::msg::JOINT_MODE_ACTIVE;
        c.kp()[j] = 5.0;
        c.kd()[j] = 0.5;
      }
      const auto period = std::chrono::nanoseconds(static_cast<long>(1e9 / config.cycle_hz));
      auto next = std::chrono::steady_clock::now();
      rt::StepContext s;
      s.period_s = 1.0 / config.cycle_hz;
      const int warmup = 200;
      for (int i = 0; i < warmup + o->cycles; ++i) {
        if (i % 100 == 0) pub.Publish(c);
        next += period;
        std::this_thread::sleep_until(next);
        s.cycle = static_cast<std::uint64_t>(i);
        driver.StepOnce(s);
      }
      us = driver.Can()->CycleTimesUs(static_cast<size_t>(o->cycles));
      driver.Deactivate();
      driver.Shutdown();
      emu.Stop();
    } catch (const std::exception& e) {
      std::cerr << "alma bench can: " << e.what() << "\n";
      throw alma::cli::ExitCode(1);
    }
    std::sort(us.begin(), us.end());
    const double median = us.empty() ? 0.0 : us[us.size() / 2], max = us.empty() ? 0.0 : us.back();
    if (o->json) {
      nlohmann::json out;
      out["buses"] = nlohmann::json::array();
      for (const auto& l : loads) out["buses"].push_back({{"name", l.name}, {"load", l.load}});
      out["cycle_us"] = {{"median", median}, {"max", max}};
      std::cout << out.dump() << std::endl;
    } else {
      for (const auto& l : loads)
        std::cout << l.name << ": " << l.frames_per_cycle << " frames, " << l.bits_per_cycle << " bits per cycle (worst case), load "
                  << l.load << "\n";
      std::cout << "driver cycle over " << us.size() << " cycles: median " << median << " us, max " << max << " us\n";
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchCan);

}  // namespace
