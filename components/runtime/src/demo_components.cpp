// Demo/test components: a JointState test-pattern talker and a counting listener.
#include "alma/runtime/demo_components.hpp"

#include <cmath>

namespace alma::runtime::demo {

void Talker::DeclareParams(ParamSchema& s) {
  s.Double("rate_hz").Default(100.0).Range(0.1, 5000).Doc("publishing rate");
  s.String("topic").Default("/alma/demo/joint_state").Doc("JointState output topic");
  s.Double("amplitude").Default(0.5).Range(0.0, 3.2).Doc("test pattern amplitude, rad");
  s.Double("frequency_hz").Default(0.5).Range(0.0, 100.0).Doc("test pattern frequency");
}

void Talker::OnConfigure(const Params& p) {
  SetRate(p.Get<double>("rate_hz"));
  amplitude_ = p.Get<double>("amplitude");
  frequency_hz_ = p.Get<double>("frequency_hz");
  publisher_ = std::make_unique<Publisher<alma::msg::JointState>>(participant(), TopicName(p.Get<std::string>("topic")),
                                                                  QosProfile::kSensor);
  message_ = alma::msg::JointState{};
  start_ns_ = SteadyNowNs();
  published_ = 0;
}

void Talker::OnCleanup() { publisher_.reset(); }

StepStatus Talker::Step(const StepContext& step) {
  const double t = static_cast<double>(step.now_ns - start_ns_) * 1e-9;
  const double w = 2.0 * M_PI * frequency_hz_;
  for (size_t i = 0; i < alma::msg::NUM_JOINTS; ++i) {
    message_.q()[i] = amplitude_ * std::sin(w * t + static_cast<double>(i));
    message_.qd()[i] = amplitude_ * w * std::cos(w * t + static_cast<double>(i));
    message_.tau()[i] = 0.0;
  }
  FillHeader(message_.header(), WallNowNs(), published_.load(), "base");
  if (!publisher_->Publish(message_)) return StepStatus::Error(2, "JointState publish refused");
  published_.fetch_add(1);
  return StepStatus::Ok();
}

void Listener::DeclareParams(ParamSchema& s) {
  s.String("topic").Default("/alma/demo/joint_state").Doc("JointState input topic");
  s.Double("min_rate_hz").Default(0.0).Range(0.0, 5000).Doc("step error when the received rate falls below (0: off)");
  s.Double("warmup_s").Default(2.0).Range(0.0, 60.0).Doc("time after activation before min_rate_hz is checked");
}

void Listener::OnConfigure(const Params& p) {
  min_rate_hz_ = p.Get<double>("min_rate_hz");
  warmup_s_ = p.Get<double>("warmup_s");
  SetRate(10.0);  // rate check
  subscription_ = std::make_unique<Subscription<alma::msg::JointState>>(
      participant(), TopicName(p.Get<std::string>("topic")), QosProfile::kSensor,
      [this](const alma::msg::JointState& m) { OnSample(m); });
}

void Listener::OnActivate() {
  activated_ns_ = SteadyNowNs();
  window_start_ns_ = activated_ns_;
  window_start_count_ = received_.load();
}

void Listener::OnCleanup() { subscription_.reset(); }

void Listener::OnSample(const alma::msg::JointState& m) {
  // Runs on the DDS thread; only this thread touches last_seq_/have_seq_.
  if (have_seq_ && m.header().seq() != last_seq_ + 1) gaps_.fetch_add(1);
  last_seq_ = m.header().seq();
  have_seq_ = true;
  received_.fetch_add(1);
}

StepStatus Listener::Step(const StepContext& step) {
  if (min_rate_hz_ <= 0.0) return StepStatus::Ok();
  const uint64_t now = SteadyNowNs();
  if (static_cast<double>(now - activated_ns_) * 1e-9 < warmup_s_) return StepStatus::Ok();
  const double window_s = static_cast<double>(now - window_start_ns_) * 1e-9;
  if (window_s < 1.0) return StepStatus::Ok();
  const double rate = static_cast<double>(received_.load() - window_start_count_) / window_s;
  window_start_ns_ = now;
  window_start_count_ = received_.load();
  if (rate < min_rate_hz_) return StepStatus::Error(3, "received rate below min_rate_hz");
  return StepStatus::Ok();
}

void RegisterDemoComponents(ComponentRegistry& registry) {
  registry.Register("demo_talker", "demo/test: publishes a JointState test pattern",
                    [](const ComponentContext& c) { return std::make_unique<Talker>(c); });
  registry.Register("demo_listener", "demo/test: counts JointState samples (optional minimum rate)",
                    [](const ComponentContext& c) { return std::make_unique<Listener>(c); });
}

}  // namespace alma::runtime::demo
