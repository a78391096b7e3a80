#pragma once
// Component base class and lifecycle (the same states as ROS 2 managed nodes):
//
//   Unconfigured --Configure--> Inactive --Activate--> Active --Deactivate--> Inactive --Cleanup--> Unconfigured
//   any state --Shutdown--> Finalized;  an exception in a hook or an error from Step() --> ErrorProcessing
//   --OnError() true--> Unconfigured, false --> Finalized.
//
// What each state guarantees: Unconfigured: no DDS entities, no resources. Inactive: parameters valid, publishers
// and subscriptions exist (comms up, inputs readable), memory allocated; no actuation. Active: Step() runs at the
// configured rate; actuators may be powered. Finalized: everything released.
//
// Hooks may throw (configuration errors: a clear message); Step() runs in the real-time loop and returns a
// StepStatus instead. See docs/runtime.md for a complete example.
#include "alma/runtime/params.hpp"
#include "alma/runtime/participant.hpp"

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace alma::runtime {

enum class LifecycleState : uint8_t { kUnconfigured, kInactive, kActive, kFinalized, kErrorProcessing };
/// "unconfigured", "inactive", "active", "finalized", "error_processing".
const char* LifecycleStateName(LifecycleState state);

/// Result of one periodic step: code 0 is success; message must be a string literal (no allocation).
struct StepStatus {
  int code = 0;
  const char* message = "";
  static StepStatus Ok() { return {}; }
  static StepStatus Error(int code, const char* message) { return {code, message}; }
  bool ok() const { return code == 0; }
};

struct StepContext {
  uint64_t now_ns = 0;       ///< steady clock at the scheduled wake-up
  uint64_t cycle = 0;        ///< steps since activation
  double period_s = 0.0;     ///< 1 / rate
};

struct ComponentContext {
  std::string name;                      ///< instance name (launch file), also the status name
  std::string type;                      ///< registered type
  Participant* participant = nullptr;    ///< null only when the component is built to validate parameters
};

class Component {
 public:
  explicit Component(const ComponentContext& context);
  virtual ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  const std::string& Name() const { return context_.name; }
  const std::string& Type() const { return context_.type; }
  LifecycleState State() const { return state_.load(std::memory_order_acquire); }
  /// Loop rate set by the component in OnConfigure (0: no periodic Step, event driven).
  double RateHz() const { return rate_hz_; }

  /// Builds the schema from DeclareParams() and validates (throws ParamError). Does not change the state.
  Params ValidateParams(const YAML::Node& params, const std::string& source, const std::string& key_prefix = "");
  /// The schema this component declares (for `alma component types --params`).
  ParamSchema Schema();

  // Transitions; each returns true on success, false after error handling (see LastError()).
  bool Configure(const YAML::Node& params, const std::string& source, const std::string& key_prefix = "");
  bool Activate();
  bool Deactivate();
  bool Cleanup();
  /// From any state to Finalized (deactivates and cleans up first when needed). Idempotent.
  void Shutdown();
  /// Runs Step() when Active; an error moves the component to ErrorProcessing and through OnError().
  /// Never throws (an exception escaping Step() is handled like an error status).
  StepStatus StepOnce(const StepContext& step);

  std::string LastError() const;
  int LastErrorCode() const { return last_error_code_.load(); }

  /// Reports a fault that does not stop the component (e.g. a driver that put its joints in damping) on
  /// ComponentStatus (error_code, last_error) while it keeps running; code 0 clears it. Real-time safe (no copy):
  /// `text` must stay valid until the fault is cleared or replaced (a literal, or a string owned by the component
  /// that the component clears before freeing). An error that stops the component replaces it.
  void ReportFault(int code, const char* text);

 protected:
  virtual void DeclareParams(ParamSchema& schema) {}
  virtual void OnConfigure(const Params& params) {}
  virtual void OnActivate() {}
  virtual void OnDeactivate() {}
  virtual void OnCleanup() {}
  virtual void OnShutdown() {}
  /// Called in ErrorProcessing with the error text; return true to recover to Unconfigured.
  virtual bool OnError(const std::string& error) { return true; }
  virtual StepStatus Step(const StepContext& step) { return StepStatus::Ok(); }

  /// Periodic rate (Hz) of Step(); call from OnConfigure. 0 disables the periodic step.
  void SetRate(double hz);
  /// The process's participant (valid from OnConfigure on).
  Participant& participant();
  /// Expands "~/x" to "/<name>/x" and validates any topic name (throws std::invalid_argument).
  std::string TopicName(const std::string& name) const;

 private:
  void SetState(LifecycleState state) { state_.store(state, std::memory_order_release); }
  bool HandleError(int code, const std::string& what);
  template <class Hook>
  bool Transition(const char* name, LifecycleState from, LifecycleState to, Hook hook);

  ComponentContext context_;
  std::atomic<LifecycleState> state_{LifecycleState::kUnconfigured};
  double rate_hz_ = 0.0;
  mutable std::mutex error_mutex_;
  std::string last_error_;
  std::atomic<int> last_error_code_{0};
  std::atomic<const char*> fault_text_{nullptr};
};

}  // namespace alma::runtime
