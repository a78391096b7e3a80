#pragma once
// ComponentHost: the executor of one process. It owns the components of the process (one or several: composition)
// and runs each in its own thread: Configure -> (once every component of the process has configured) Activate ->
// periodic Step() at the component's rate (absolute
// CLOCK_MONOTONIC deadlines; a late step counts as an overrun and the schedule skips ahead) -> on stop:
// Deactivate -> Cleanup -> Shutdown. Each thread publishes the component's ComponentStatus on
// /alma/component_status about twice a second and on every transition.
//
// Simulation clock (`clock: sim` in a launch file, ComponentSpec::clock = "sim"): those components are not stepped
// by their own thread but, in launch order, by one host thread driven by /alma/sim/clock (SimClock): at every tick
// each component whose period is due gets StepContext::now_ns = simulation time. After the due components of tick
// k have stepped, the host answers k on /alma/sim/lockstep_ack (frame_id = each of Options::lockstep_names), so a lockstep
// simulator that lists that name waits for them (docs/sim.md). The host answers only once all its sim-clocked
// components are Active (or have failed), so the simulation does not start without its controllers.
#include "alma/runtime/component.hpp"
#include "alma/runtime/registry.hpp"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace alma::runtime {

/// The topic every component reports its lifecycle state and loop timings on.
inline constexpr const char* kComponentStatusTopic = "/alma/component_status";

struct ComponentSpec {
  ComponentSpec() = default;
  ComponentSpec(std::string name_, std::string type_, YAML::Node params_ = {}, std::string source_ = "",
                std::string key_prefix_ = "", std::string clock_ = "")
      : name(std::move(name_)), type(std::move(type_)), params(std::move(params_)), source(std::move(source_)),
        key_prefix(std::move(key_prefix_)), clock(std::move(clock_)) {}
  std::string name;
  std::string type;
  YAML::Node params;        ///< map of parameters (may be null)
  std::string source;       ///< file named in parameter errors
  std::string key_prefix;   ///< key path of `params` inside `source`
  std::string clock;        ///< "" or "steady": own thread on CLOCK_MONOTONIC; "sim": stepped by the sim clock
};

/// Real-time execution of one process (launch file: `realtime: {priority: 80, cpu: 1, lock_memory: true,
/// one_thread: true}`; docs/deploy.md). Missing privileges give a warning on stderr, never a failure.
struct RealtimeOptions {
  int priority = 0;          ///< SCHED_FIFO priority (1..99) of the component threads; 0: normal scheduling
  int cpu = -1;              ///< pin the component threads to this CPU; -1: no affinity
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) when the host starts
  /// Step every steady-clock component in ONE thread, in launch order, each at its own rate (the tick is the
  /// fastest component's period): e.g. estimator -> wbc -> joint_driver in one SCHED_FIFO loop, no hand-over
  /// latency between them. The component threads then only configure, activate and shut down.
  bool one_thread = false;
};

class ComponentHost {
 public:
  struct Options {
    double status_period_s = 0.5;
    bool realtime = false;      ///< SCHED_FIFO for component threads when permitted (priority 50)
    RealtimeOptions rt;         ///< priority, affinity, memory lock, one real-time thread (overrides `realtime`)
    /// frame_id of the lockstep answers (clock: sim), one answer per name (`alma launch`: the process names)
    std::vector<std::string> lockstep_names = {"alma_host"};
    std::string sim_clock_topic = "/alma/sim/clock";       ///< SimClock ticks (clock: sim)
    std::string lockstep_ack_topic = "/alma/sim/lockstep_ack";
  };

  explicit ComponentHost(Participant& participant, const ComponentRegistry& registry = ComponentRegistry::Global());
  ComponentHost(Participant& participant, const ComponentRegistry& registry, Options options);
  ~ComponentHost();  ///< stops and joins

  /// Creates a component of a registered type (throws std::invalid_argument for an unknown type, a duplicate name
  /// or an unknown clock).
  Component& Add(const ComponentSpec& spec);
  /// Adds an already constructed component (tests).
  Component& Add(std::unique_ptr<Component> component, YAML::Node params = {}, std::string source = "<inline>",
                 std::string clock = "");

  /// Starts one thread per component (configure, activate, run).
  void Start();
  /// Asks every component to stop (thread-safe); Join() waits for the clean shutdown.
  void RequestStop();
  void Join();
  /// True when every component thread has ended (finished or failed).
  bool AllStopped() const;
  /// True if any component failed to configure/activate or reported a step error.
  bool AnyFailed() const;

  Component* Find(const std::string& name);
  size_t Size() const;
  /// `clock: sim` diagnostics: ticks received on the simulation clock topic, and lockstep answers sent.
  uint64_t SimClockTicksReceived() const;
  uint64_t SimClockAnswersSent() const;

 private:
  struct Entry;
  void RunComponent(Entry& entry);
  struct SimClockDriver;
  void RunSimClock();
  void RunGroup();  ///< RealtimeOptions::one_thread: steps the grouped components
  void ApplyRealtime(const std::string& who) const;
  std::thread group_thread_;
  std::atomic<bool> group_running_{false};
  Participant& participant_;
  const ComponentRegistry& registry_;
  Options options_;
  std::vector<std::unique_ptr<Entry>> entries_;
  std::atomic<bool> stop_{false};
  std::mutex barrier_mutex_;  // configure barrier: every component configures before any activates
  // Components of one host shut down one at a time: deleting the DDS endpoints of several components of one
  // participant from several threads at once crashed Fast DDS 2.9 (a reader's WriterProxy destructor while another
  // component deleted its writers; seen about once in 12 composed ball-throw runs).
  std::mutex shutdown_mutex_;
  std::condition_variable barrier_cv_;
  size_t configured_ = 0;
  bool started_ = false;
  struct StatusWriter;
  std::unique_ptr<StatusWriter> status_;
  std::unique_ptr<SimClockDriver> sim_clock_;
};

/// Blocks SIGINT and SIGTERM in the calling thread (call in main before any thread, including DDS's, exists),
/// so that WaitForTerminationSignal() receives them synchronously.
void BlockTerminationSignals();
/// Waits up to timeout_ms for SIGINT/SIGTERM (blocked by BlockTerminationSignals); returns the signal or 0.
int WaitForTerminationSignal(int timeout_ms);

}  // namespace alma::runtime
