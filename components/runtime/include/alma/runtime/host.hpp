#pragma once
// ComponentHost: the executor of one process. It owns the components of the process (one or several: composition)
// and runs each in its own thread: Configure -> Activate -> periodic Step() at the component's rate (absolute
// CLOCK_MONOTONIC deadlines; a late step counts as an overrun and the schedule skips ahead) -> on stop:
// Deactivate -> Cleanup -> Shutdown. Each thread publishes the component's ComponentStatus on
// /alma/component_status about twice a second and on every transition.
#include "alma/runtime/component.hpp"
#include "alma/runtime/registry.hpp"

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace alma::runtime {

/// The topic every component reports its lifecycle state and loop timings on.
inline constexpr const char* kComponentStatusTopic = "/alma/component_status";

struct ComponentSpec {
  std::string name;
  std::string type;
  YAML::Node params;        ///< map of parameters (may be null)
  std::string source;       ///< file named in parameter errors
  std::string key_prefix;   ///< key path of `params` inside `source`
};

class ComponentHost {
 public:
  struct Options {
    double status_period_s = 0.5;
    bool realtime = false;      ///< SCHED_FIFO for component threads when permitted (priority 50)
  };

  explicit ComponentHost(Participant& participant, const ComponentRegistry& registry = ComponentRegistry::Global());
  ComponentHost(Participant& participant, const ComponentRegistry& registry, Options options);
  ~ComponentHost();  ///< stops and joins

  /// Creates a component of a registered type (throws std::invalid_argument for an unknown type or a duplicate name).
  Component& Add(const ComponentSpec& spec);
  /// Adds an already constructed component (tests).
  Component& Add(std::unique_ptr<Component> component, YAML::Node params = {}, std::string source = "<inline>");

  /// Starts one thread per component (configure, activate, run).
  void Start();
  /// Asks every component to stop (thread-safe, async-signal-safe); Join() waits for the clean shutdown.
  void RequestStop();
  void Join();
  /// True when every component thread has ended (finished or failed).
  bool AllStopped() const;
  /// True if any component failed to configure/activate or reported a step error.
  bool AnyFailed() const;

  Component* Find(const std::string& name);
  size_t Size() const;

 private:
  struct Entry;
  void RunComponent(Entry& entry);
  Participant& participant_;
  const ComponentRegistry& registry_;
  Options options_;
  std::vector<std::unique_ptr<Entry>> entries_;
  std::atomic<bool> stop_{false};
  bool started_ = false;
  struct StatusWriter;
  std::unique_ptr<StatusWriter> status_;
};

/// Blocks SIGINT and SIGTERM in the calling thread (call in main before any thread, including DDS's, exists),
/// so that WaitForTerminationSignal() receives them synchronously.
void BlockTerminationSignals();
/// Waits up to timeout_ms for SIGINT/SIGTERM (blocked by BlockTerminationSignals); returns the signal or 0.
int WaitForTerminationSignal(int timeout_ms);

}  // namespace alma::runtime
