// Component lifecycle (Unconfigured -> Inactive -> Active -> Finalized, ErrorProcessing on errors).
#include "alma/runtime/component.hpp"

#include "alma/runtime/topic_name.hpp"

#include <stdexcept>

namespace alma::runtime {

const char* LifecycleStateName(LifecycleState state) {
  switch (state) {
    case LifecycleState::kUnconfigured: return "unconfigured";
    case LifecycleState::kInactive: return "inactive";
    case LifecycleState::kActive: return "active";
    case LifecycleState::kFinalized: return "finalized";
    case LifecycleState::kErrorProcessing: return "error_processing";
  }
  return "unknown";
}

Component::Component(const ComponentContext& context) : context_(context) {}
Component::~Component() = default;

ParamSchema Component::Schema() {
  ParamSchema schema;
  DeclareParams(schema);
  return schema;
}

Params Component::ValidateParams(const YAML::Node& params, const std::string& source, const std::string& key_prefix) {
  return Schema().Validate(params, source, key_prefix);
}

void Component::SetRate(double hz) {
  if (!(hz >= 0.0)) throw std::invalid_argument("component '" + Name() + "': rate must be >= 0 Hz");
  rate_hz_ = hz;
}

Participant& Component::participant() {
  if (context_.participant == nullptr) {
    throw std::logic_error("component '" + Name() + "' has no participant (built only to validate parameters)");
  }
  return *context_.participant;
}

std::string Component::TopicName(const std::string& name) const { return ExpandTopicName(name, Name()); }

std::string Component::LastError() const {
  if (const char* fault = fault_text_.load(std::memory_order_acquire)) return fault;
  std::lock_guard<std::mutex> lock(error_mutex_);
  return last_error_;
}

void Component::ReportFault(int code, const char* text) {
  fault_text_.store(code == 0 ? nullptr : (text ? text : ""), std::memory_order_release);
  last_error_code_.store(code);
}

bool Component::HandleError(int code, const std::string& what) {
  fault_text_.store(nullptr, std::memory_order_release);
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    last_error_ = what;
  }
  last_error_code_.store(code == 0 ? 1 : code);
  SetState(LifecycleState::kErrorProcessing);
  bool recovered = false;
  try {
    recovered = OnError(what);
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    last_error_ += std::string("; OnError failed: ") + e.what();
  }
  if (recovered) {
    try {
      OnCleanup();
    } catch (...) {
      recovered = false;
    }
  }
  if (recovered) {
    SetState(LifecycleState::kUnconfigured);
  } else {
    try {
      OnShutdown();
    } catch (...) {
    }
    SetState(LifecycleState::kFinalized);
  }
  return false;
}

template <class Hook>
bool Component::Transition(const char* name, LifecycleState from, LifecycleState to, Hook hook) {
  if (State() != from) {
    throw std::logic_error(std::string("component '") + Name() + "': " + name + " needs state " +
                           LifecycleStateName(from) + ", it is " + LifecycleStateName(State()));
  }
  try {
    hook();
  } catch (const std::exception& e) {
    return HandleError(1, std::string(name) + " failed: " + e.what());
  }
  SetState(to);
  return true;
}

bool Component::Configure(const YAML::Node& params, const std::string& source, const std::string& key_prefix) {
  return Transition("configure", LifecycleState::kUnconfigured, LifecycleState::kInactive, [&] {
    const Params validated = ValidateParams(params, source, key_prefix);
    rate_hz_ = 0.0;
    OnConfigure(validated);
  });
}

bool Component::Activate() {
  return Transition("activate", LifecycleState::kInactive, LifecycleState::kActive, [&] { OnActivate(); });
}

bool Component::Deactivate() {
  return Transition("deactivate", LifecycleState::kActive, LifecycleState::kInactive, [&] { OnDeactivate(); });
}

bool Component::Cleanup() {
  return Transition("cleanup", LifecycleState::kInactive, LifecycleState::kUnconfigured, [&] { OnCleanup(); });
}

void Component::Shutdown() {
  if (State() == LifecycleState::kFinalized) return;
  if (State() == LifecycleState::kActive && !Deactivate()) return;  // error handling finalizes or unconfigures
  if (State() == LifecycleState::kInactive && !Cleanup()) return;
  if (State() == LifecycleState::kFinalized) return;
  try {
    OnShutdown();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    last_error_ = std::string("shutdown failed: ") + e.what();
  }
  SetState(LifecycleState::kFinalized);
}

StepStatus Component::StepOnce(const StepContext& step) {
  if (State() != LifecycleState::kActive) return StepStatus::Ok();
  StepStatus status;
  try {
    status = Step(step);
  } catch (const std::exception& e) {
    HandleError(1, std::string("step threw: ") + e.what());
    return StepStatus::Error(1, "step threw an exception");
  }
  if (!status.ok()) {
    HandleError(status.code, std::string("step failed: ") + status.message);
  }
  return status;
}

}  // namespace alma::runtime
