// `alma launch`, `alma run`, `alma topic list|echo|hz|info`, `alma component list|types`.
#include "alma/cli/data_path.hpp"
#include "alma/cli/registry.hpp"
#include "alma/runtime/demo_components.hpp"
#include "alma/runtime/graph.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/introspection.hpp"
#include "alma/runtime/launch.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/topic_name.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

namespace {

using namespace alma::runtime;
using Clock = std::chrono::steady_clock;

// The demo/test components are part of every `alma` binary.
const bool kDemoRegistered = [] {
  demo::RegisterDemoComponents(ComponentRegistry::Global());
  return true;
}();

std::string SelfExecutable() {
  char buffer[4096];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof(buffer) - 1);
  if (n <= 0) return "alma";
  buffer[n] = '\0';
  return buffer;
}

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// Waits up to `seconds` for discovery; returns the type of `topic` ("" if not seen).
std::string DiscoverType(Participant& participant, const std::string& topic, double seconds) {
  const auto start = Clock::now();
  while (true) {
    for (const auto& t : DiscoveredTopics(participant)) {
      if (t.name == topic) return t.type;
    }
    if (Seconds(start) > seconds || WaitForTerminationSignal(50) != 0) return "";
  }
}

void AddLaunch(CLI::App& app) {
  auto* cmd = app.add_subcommand("launch", "Start the components of a launch file, monitor them, stop on Ctrl-C/SIGTERM");
  auto file = std::make_shared<std::string>();
  auto process = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(0.0);
  auto stop_timeout = std::make_shared<double>(10.0);
  auto composed = std::make_shared<bool>(false);
  auto check = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("launch_file", *file, "Launch file (YAML), see docs/runtime.md")->required()->transform(alma::cli::DataPath());
  cmd->add_option("--duration", *duration, "Stop everything after this many seconds (default: run until Ctrl-C)");
  cmd->add_option("--stop-timeout", *stop_timeout, "Seconds to wait for a clean stop before SIGKILL")
      ->capture_default_str();
  cmd->add_flag("--composed", *composed, "Run every component in this one process (ignores the process split)");
  cmd->add_flag("--check", *check, "Only validate the launch file and every component's parameters");
  cmd->add_flag("-q,--quiet", *quiet, "Print only errors");
  cmd->add_option("--process", *process, "Internal: run one process of the launch file (used by the launcher)")
      ->group("");
  cmd->callback([=] {
    LaunchFile launch;
    try {
      launch = LoadLaunchFile(*file);
    } catch (const std::exception& e) {
      std::cerr << "alma launch: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
    if (*check) {
      for (const auto& p : launch.processes) {
        std::cout << "process " << p.name << ":";
        for (const auto& c : p.components) std::cout << " " << c.name << " (" << c.type << ")";
        std::cout << "\n";
      }
      std::cout << "launch file OK: " << launch.processes.size() << " processes\n";
      return;
    }
    int rc = 0;
    if (!process->empty()) {
      rc = RunLaunchProcess(launch, *process);
    } else {
      LaunchOptions options;
      options.executable = SelfExecutable();
      options.duration_s = *duration;
      options.stop_timeout_s = *stop_timeout;
      options.composed = *composed;
      options.quiet = *quiet;
      rc = RunLaunch(launch, options);
    }
    if (rc != 0) throw alma::cli::ExitCode(rc);
  });
}

void AddRun(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run one component in this process (Ctrl-C stops it)");
  auto type = std::make_shared<std::string>();
  auto name = std::make_shared<std::string>();
  auto params = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(0.0);
  cmd->add_option("type", *type, "Registered component type (see `alma component types`)")->required();
  cmd->add_option("--name", *name, "Instance name (default: the type)");
  cmd->add_option("--params", *params, "Parameter file (YAML)")->transform(alma::cli::DataPath());
  cmd->add_option("--duration", *duration, "Stop after this many seconds");
  cmd->callback([=] {
    LaunchFile launch;
    launch.path = "<alma run>";
    launch.transport = DefaultTransportConfig();
    ComponentSpec spec;
    spec.type = *type;
    spec.name = name->empty() ? *type : *name;
    spec.source = "<no parameter file>";
    try {
      const ComponentTypeInfo* info = ComponentRegistry::Global().Find(spec.type);
      if (info == nullptr) ComponentRegistry::Global().Create(spec.type, {});  // throws naming the known types
      if (!params->empty()) {
        spec.params = YAML::LoadFile(*params);
        spec.source = *params;
      }
      ComponentRegistry::Global().Create(spec.type, {spec.name, spec.type, nullptr})->ValidateParams(spec.params, spec.source);
    } catch (const std::exception& e) {
      std::cerr << "alma run: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
    LaunchProcess process;
    process.name = spec.name;
    process.components.push_back(spec);
    launch.processes.push_back(process);
    const int rc = RunLaunchProcess(launch, spec.name, *duration);
    if (rc != 0) throw alma::cli::ExitCode(rc);
  });
}

void AddTopic(CLI::App& app) {
  auto* topic = app.add_subcommand("topic", "Inspect DDS topics (like `ros2 topic`)");
  topic->require_subcommand(1);

  {
    auto* cmd = topic->add_subcommand("list", "List the topics that other participants publish or subscribe to");
    auto wait = std::make_shared<double>(2.0);
    auto types = std::make_shared<bool>(false);
    auto verbose = std::make_shared<bool>(false);
    auto participants = std::make_shared<bool>(false);
    cmd->add_option("--wait", *wait, "Seconds of discovery before printing")->capture_default_str();
    cmd->add_flag("--participants", *participants, "Print the discovered participants and their locators instead");
    cmd->add_flag("-t,--show-types", *types, "Also print each topic's type");
    cmd->add_flag("-v,--verbose", *verbose, "Also print publisher and subscriber counts");
    cmd->callback([=] {
      BlockTerminationSignals();
      Participant participant("alma_topic_list");
      const auto start = Clock::now();
      while (Seconds(start) < *wait && WaitForTerminationSignal(50) == 0) {
      }
      if (*participants) {
        for (const auto& p : DiscoveredParticipantInfo(participant)) {
          std::cout << p.name << ":";
          for (const auto& l : p.locators) std::cout << " " << l;
          std::cout << "\n";
        }
        return;
      }
      for (const auto& t : DiscoveredTopics(participant)) {
        std::cout << t.name;
        if (*types || *verbose) std::cout << " [" << t.type << "]";
        if (*verbose) std::cout << " publishers: " << t.publishers << " subscribers: " << t.subscribers;
        std::cout << "\n";
      }
    });
  }
  {
    auto* cmd = topic->add_subcommand("echo", "Print the messages of a topic (JSON, '---' between messages)");
    auto name = std::make_shared<std::string>();
    auto count = std::make_shared<int>(0);
    auto timeout = std::make_shared<double>(0.0);
    auto qos = std::make_shared<std::string>("sensor");
    auto lines = std::make_shared<bool>(false);
    cmd->add_option("topic", *name, "Topic name, e.g. /alma/joint_state")->required();
    cmd->add_option("-n,--count", *count, "Exit after this many messages (0: until Ctrl-C)");
    cmd->add_option("--timeout", *timeout, "Exit with code 1 after this many seconds without all messages (0: never)");
    cmd->add_option("--qos", *qos, "Reader QoS profile: sensor (best effort, matches every writer), state, plan, "
                                   "status, command, default")
        ->capture_default_str();
    cmd->add_flag("--json-lines", *lines, "One compact JSON object per line, no separators");
    cmd->callback([=] {
      BlockTerminationSignals();
      const std::string topic_name = ExpandTopicName(*name);
      const QosProfile profile = QosProfileFromName(*qos);
      Participant participant("alma_topic_echo");
      const double discovery = *timeout > 0 ? *timeout : 1e9;
      const std::string type = DiscoverType(participant, topic_name, discovery);
      if (type.empty()) {
        std::cerr << "alma topic echo: topic '" << topic_name << "' not found\n";
        throw alma::cli::ExitCode(1);
      }
      const MessageInfo* info = FindMessage(type);
      if (info == nullptr) {
        std::cerr << "alma topic echo: type '" << type << "' of '" << topic_name << "' is not an alma message\n";
        throw alma::cli::ExitCode(1);
      }
      std::mutex mutex;
      std::atomic<int> printed{0};
      GenericSubscription sub(participant, topic_name, *info, profile, [&](const void* sample) {
        std::lock_guard<std::mutex> lock(mutex);
        if (*count > 0 && printed.load() >= *count) return;
        std::cout << info->to_json(sample, *lines ? -1 : 2) << "\n";
        if (!*lines) std::cout << "---\n";
        std::cout.flush();
        printed.fetch_add(1);
      });
      const auto start = Clock::now();
      while (WaitForTerminationSignal(50) == 0) {
        if (*count > 0 && printed.load() >= *count) return;
        if (*timeout > 0 && Seconds(start) > *timeout) {
          std::cerr << "alma topic echo: timeout after " << printed.load() << " messages\n";
          throw alma::cli::ExitCode(1);
        }
      }
    });
  }
  {
    auto* cmd = topic->add_subcommand("hz", "Print the publishing rate of a topic");
    auto name = std::make_shared<std::string>();
    auto window = std::make_shared<int>(10000);
    auto duration = std::make_shared<double>(0.0);
    cmd->add_option("topic", *name, "Topic name")->required();
    cmd->add_option("-w,--window", *window, "Number of intervals in the statistics window")->capture_default_str();
    cmd->add_option("--duration", *duration, "Exit after this many seconds (0: until Ctrl-C)");
    cmd->callback([=] {
      BlockTerminationSignals();
      const std::string topic_name = ExpandTopicName(*name);
      Participant participant("alma_topic_hz");
      const std::string type = DiscoverType(participant, topic_name, *duration > 0 ? *duration : 1e9);
      const MessageInfo* info = type.empty() ? nullptr : FindMessage(type);
      if (info == nullptr) {
        std::cerr << "alma topic hz: topic '" << topic_name << "' not found or not an alma message\n";
        throw alma::cli::ExitCode(1);
      }
      std::mutex mutex;
      std::deque<double> intervals;
      Clock::time_point last{};
      bool have_last = false;
      uint64_t total = 0;
      GenericSubscription sub(participant, topic_name, *info, QosProfile::kSensor, [&](const void*) {
        const auto now = Clock::now();
        std::lock_guard<std::mutex> lock(mutex);
        ++total;
        if (have_last) {
          intervals.push_back(std::chrono::duration<double>(now - last).count());
          if (static_cast<int>(intervals.size()) > *window) intervals.pop_front();
        }
        last = now;
        have_last = true;
      });
      const auto start = Clock::now();
      auto next_print = Clock::now() + std::chrono::seconds(1);
      bool any = false;
      while (WaitForTerminationSignal(50) == 0) {
        if (Clock::now() >= next_print) {
          next_print += std::chrono::seconds(1);
          std::lock_guard<std::mutex> lock(mutex);
          if (intervals.empty()) {
            std::cout << "no new messages\n";
          } else {
            double sum = 0, min = 1e9, max = 0;
            for (double d : intervals) sum += d, min = std::min(min, d), max = std::max(max, d);
            const double mean = sum / static_cast<double>(intervals.size());
            double var = 0;
            for (double d : intervals) var += (d - mean) * (d - mean);
            const double stddev = std::sqrt(var / static_cast<double>(intervals.size()));
            std::printf("average rate: %.3f\n\tmin: %.6fs max: %.6fs std dev: %.6fs window: %zu\n", 1.0 / mean, min,
                        max, stddev, intervals.size() + 1);
            any = true;
          }
          std::fflush(stdout);
        }
        if (*duration > 0 && Seconds(start) > *duration) break;
      }
      if (!any && *duration > 0) throw alma::cli::ExitCode(1);
    });
  }
  {
    auto* cmd = topic->add_subcommand("types", "List the message types alma knows");
    cmd->callback([] {
      for (const auto& m : AllMessages()) std::cout << m.type_name << "\n";
    });
  }
}

void AddComponent(CLI::App& app) {
  auto* component = app.add_subcommand("component", "Inspect components (states from ComponentStatus)");
  component->require_subcommand(1);
  {
    auto* cmd = component->add_subcommand("list", "List running components with lifecycle state and loop timings");
    auto wait = std::make_shared<double>(2.0);
    auto json = std::make_shared<bool>(false);
    cmd->add_option("--wait", *wait, "Seconds to collect ComponentStatus messages")->capture_default_str();
    cmd->add_flag("--json", *json, "Print one JSON ComponentStatus per line");
    cmd->callback([=] {
      BlockTerminationSignals();
      Participant participant("alma_component_list");
      std::mutex mutex;
      std::map<std::string, alma::msg::ComponentStatus> latest;
      Subscription<alma::msg::ComponentStatus> sub(participant, kComponentStatusTopic, QosProfile::kStatus,
                                                   [&](const alma::msg::ComponentStatus& s) {
                                                     std::lock_guard<std::mutex> lock(mutex);
                                                     latest[s.name().to_string()] = s;
                                                   });
      const auto start = Clock::now();
      while (Seconds(start) < *wait && WaitForTerminationSignal(50) == 0) {
      }
      std::lock_guard<std::mutex> lock(mutex);
      const MessageInfo* info = FindMessage("ComponentStatus");
      if (*json) {
        for (const auto& [name, s] : latest) std::cout << info->to_json(&s, -1) << "\n";
        return;
      }
      std::printf("%-20s %-18s %-17s %7s %8s %10s %8s %10s %10s  %s\n", "NAME", "TYPE", "STATE", "PID", "RATE_HZ",
                  "CYCLES", "OVERRUNS", "MEDIAN_US", "MAX_US", "LAST_ERROR");
      for (const auto& [name, s] : latest) {
        static const char* kStates[] = {"unconfigured", "inactive", "active", "finalized", "error_processing"};
        const auto state = static_cast<size_t>(s.state());
        std::printf("%-20s %-18s %-17s %7u %8.1f %10llu %8llu %10.1f %10.1f  %s\n", name.c_str(),
                    s.type().to_string().c_str(), state < 5 ? kStates[state] : "?", s.pid(), s.rate_hz(),
                    static_cast<unsigned long long>(s.cycles()), static_cast<unsigned long long>(s.overruns()),
                    s.loop_median_us(), s.loop_max_us(), s.last_error().to_string().c_str());
      }
    });
  }
  {
    auto* cmd = component->add_subcommand("types", "List the registered component types");
    auto params = std::make_shared<bool>(false);
    cmd->add_flag("-p,--params", *params, "Also print each type's parameters");
    cmd->callback([=] {
      for (const auto* t : ComponentRegistry::Global().List()) {
        std::cout << t->type << ": " << t->description << "\n";
        if (*params) {
          std::cout << t->factory({t->type, t->type, nullptr})->Schema().Describe();
        }
      }
    });
  }
  {
    // Readiness check for service managers (config/systemd, docs/deploy.md): actuators start only after this.
    auto* cmd = component->add_subcommand(
        "wait-active", "Wait until every named component reports Active on ComponentStatus (exit 0), or time out "
                       "(exit 1, naming the missing ones and their states)");
    auto names = std::make_shared<std::vector<std::string>>();
    auto timeout = std::make_shared<double>(30.0);
    cmd->add_option("names", *names, "Component names")->required();
    cmd->add_option("--timeout", *timeout, "Seconds")->capture_default_str()->check(CLI::PositiveNumber);
    cmd->callback([=] {
      BlockTerminationSignals();
      Participant participant("alma_component_wait");
      std::mutex mutex;
      std::map<std::string, int> state;  // newest state by name (last sample wins)
      Subscription<alma::msg::ComponentStatus> sub(participant, kComponentStatusTopic, QosProfile::kStatus,
                                                   [&](const alma::msg::ComponentStatus& s) {
                                                     std::lock_guard<std::mutex> lock(mutex);
                                                     state[s.name().to_string()] = static_cast<int>(s.state());
                                                   });
      static const char* kStates[] = {"unconfigured", "inactive", "active", "finalized", "error_processing"};
      const auto start = Clock::now();
      std::string missing;
      while (true) {
        missing.clear();
        {
          std::lock_guard<std::mutex> lock(mutex);
          for (const auto& n : *names) {
            auto it = state.find(n);
            if (it == state.end()) {
              missing += " " + n + " (not seen)";
            } else if (it->second != static_cast<int>(alma::msg::LIFECYCLE_ACTIVE)) {
              missing += " " + n + " (" + (it->second >= 0 && it->second < 5 ? kStates[it->second] : "?") + ")";
            }
          }
        }
        if (missing.empty()) {
          std::cout << "alma component wait-active: all " << names->size() << " active\n";
          return;
        }
        if (Seconds(start) >= *timeout || WaitForTerminationSignal(50) != 0) break;
      }
      std::cerr << "alma component wait-active: not active after " << *timeout << " s:" << missing << "\n";
      throw alma::cli::ExitCode(1);
    });
  }
}

ALMA_CLI_COMMAND("", AddLaunch);
ALMA_CLI_COMMAND("", AddRun);
ALMA_CLI_COMMAND("", AddTopic);
ALMA_CLI_COMMAND("", AddComponent);

}  // namespace
