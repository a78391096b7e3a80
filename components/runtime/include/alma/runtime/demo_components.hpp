#pragma once
// Demo/test components (not part of the robot stack): they exercise launch files, composition, `alma topic` and
// the network tests before the real components exist.
//
// demo_talker   publishes a JointState test pattern (q_i = amplitude sin(2 pi f t + i), qd its derivative) at
//               rate_hz on `topic` (sensor QoS). Params: rate_hz [0.1, 5000] (100), topic (/alma/demo/joint_state),
//               amplitude [0, 3.2] (0.5), frequency_hz [0, 100] (0.5).
// demo_listener subscribes to `topic` and counts samples and sequence gaps; with min_rate_hz > 0 it reports a
//               step error when, after warmup_s, the received rate over a 1 s window falls below it.
//               Params: topic (/alma/demo/joint_state), min_rate_hz [0, 5000] (0), warmup_s [0, 60] (2).
#include "alma/runtime/registry.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <atomic>
#include <memory>

namespace alma::runtime::demo {

class Talker : public Component {
 public:
  using Component::Component;
  uint64_t Published() const { return published_.load(); }

 protected:
  void DeclareParams(ParamSchema& schema) override;
  void OnConfigure(const Params& params) override;
  void OnCleanup() override;
  StepStatus Step(const StepContext& step) override;

 private:
  std::unique_ptr<Publisher<alma::msg::JointState>> publisher_;
  alma::msg::JointState message_{};
  double amplitude_ = 0.5;
  double frequency_hz_ = 0.5;
  uint64_t start_ns_ = 0;
  std::atomic<uint64_t> published_{0};
};

class Listener : public Component {
 public:
  using Component::Component;
  uint64_t Received() const { return received_.load(); }
  uint64_t Gaps() const { return gaps_.load(); }

 protected:
  void DeclareParams(ParamSchema& schema) override;
  void OnConfigure(const Params& params) override;
  void OnActivate() override;
  void OnCleanup() override;
  StepStatus Step(const StepContext& step) override;

 private:
  void OnSample(const alma::msg::JointState& message);
  std::unique_ptr<Subscription<alma::msg::JointState>> subscription_;
  std::atomic<uint64_t> received_{0};
  std::atomic<uint64_t> gaps_{0};
  uint64_t last_seq_ = 0;
  bool have_seq_ = false;
  double min_rate_hz_ = 0.0;
  double warmup_s_ = 2.0;
  uint64_t activated_ns_ = 0;
  uint64_t window_start_ns_ = 0;
  uint64_t window_start_count_ = 0;
};

/// Registers demo_talker and demo_listener in `registry` (the `alma` CLI registers them in the global one).
void RegisterDemoComponents(ComponentRegistry& registry);

}  // namespace alma::runtime::demo
