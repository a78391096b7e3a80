// The component example of docs/runtime.md, compiled and run: it must keep working as documented.
#include "alma/runtime/host.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

// ---- begin of the example in docs/runtime.md ----
class Damper : public alma::runtime::Component {          // JointState in, damping JointCommand out
 public:
  using Component::Component;
 protected:
  void DeclareParams(alma::runtime::ParamSchema& s) override {
    s.Double("rate_hz").Default(1000.0).Range(1, 5000);
    s.DoubleList("kd").Size(18).Range(0, 50).Required();
  }
  void OnConfigure(const alma::runtime::Params& p) override {    // allocate everything here
    SetRate(p.Get<double>("rate_hz"));
    kd_ = p.Get<std::vector<double>>("kd");
    state_ = std::make_unique<alma::runtime::Subscription<alma::msg::JointState>>(
        participant(), "/alma/joint_state", alma::runtime::QosProfile::kSensor);
    cmd_pub_ = std::make_unique<alma::runtime::Publisher<alma::msg::JointCommand>>(
        participant(), "/alma/joint_command", alma::runtime::QosProfile::kCommand);
  }
  void OnCleanup() override { state_.reset(); cmd_pub_.reset(); }
  alma::runtime::StepStatus Step(const alma::runtime::StepContext& s) override {  // no allocation, no throw
    if (!state_->Latest(js_)) return alma::runtime::StepStatus::Ok();              // no input yet
    for (size_t i = 0; i < alma::msg::NUM_JOINTS; ++i) {
      cmd_.mode()[i] = alma::msg::JOINT_MODE_ACTIVE;
      cmd_.kd()[i] = kd_[i];
    }
    alma::runtime::FillHeader(cmd_.header(), s.now_ns, s.cycle, "");
    return cmd_pub_->Publish(cmd_) ? alma::runtime::StepStatus::Ok()
                                   : alma::runtime::StepStatus::Error(1, "JointCommand publish refused");
  }
 private:
  std::vector<double> kd_;
  alma::msg::JointState js_{};
  alma::msg::JointCommand cmd_{};
  std::unique_ptr<alma::runtime::Subscription<alma::msg::JointState>> state_;
  std::unique_ptr<alma::runtime::Publisher<alma::msg::JointCommand>> cmd_pub_;
};
ALMA_REGISTER_COMPONENT(Damper, "damper", "damping joint commands from JointState");  // in your cli/*.cpp
// ---- end of the example ----

using namespace alma::runtime;

TEST(DocsExample, DamperTurnsJointStateIntoCommands) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<alma::msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
  Subscription<alma::msg::JointCommand> cmd_sub(test_side, "/alma/joint_command", QosProfile::kCommand);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);  // the global registry, filled by ALMA_REGISTER_COMPONENT
  host.Add({"damper", "damper", YAML::Load("rate_hz: 200\nkd: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18]"),
            "<test>", ""});
  host.Start();
  ASSERT_TRUE(testkit::WaitUntil([&] { return js_pub.MatchedSubscriptions() > 0; }));
  alma::msg::JointState js{};
  ASSERT_TRUE(testkit::WaitUntil([&] {
    js_pub.Publish(js);
    return cmd_sub.Count() > 5;
  }));
  alma::msg::JointCommand cmd;
  ASSERT_TRUE(cmd_sub.Latest(cmd));
  EXPECT_EQ(cmd.mode()[0], alma::msg::JOINT_MODE_ACTIVE);
  EXPECT_DOUBLE_EQ(cmd.kd()[17], 18.0);
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(DocsExample, MissingRequiredParameterIsReported) {
  Participant p("host", testkit::IsolatedTransport());
  ComponentHost host(p);
  Component& damper = host.Add({"damper", "damper", YAML::Load("rate_hz: 200"), "damper.yaml", ""});
  EXPECT_FALSE(damper.Configure(YAML::Load("rate_hz: 200"), "damper.yaml"));
  EXPECT_NE(damper.LastError().find("damper.yaml: missing required key 'kd' (a list of 18 numbers, each in [0, 50])"),
            std::string::npos)
      << damper.LastError();
}
