// Lifecycle transitions, error handling, and the executor reporting ComponentStatus.
#include "alma/runtime/demo_components.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <map>
#include <mutex>

using namespace alma::runtime;

namespace {

struct Calls {
  std::vector<std::string> log;
};

class Probe : public Component {
 public:
  Probe(const ComponentContext& c, Calls* calls) : Component(c), calls_(calls) {}
  std::string fail_in;   // hook name that throws
  bool recover = true;   // OnError result
  int step_error_at = -1;

 protected:
  void DeclareParams(ParamSchema& s) override { s.Double("rate_hz").Default(50.0).Range(1, 1000); }
  void OnConfigure(const Params& p) override {
    Hook("configure");
    SetRate(p.Get<double>("rate_hz"));
  }
  void OnActivate() override { Hook("activate"); }
  void OnDeactivate() override { Hook("deactivate"); }
  void OnCleanup() override { Hook("cleanup"); }
  void OnShutdown() override { Hook("shutdown"); }
  bool OnError(const std::string& e) override {
    calls_->log.push_back("error");
    return recover;
  }
  StepStatus Step(const StepContext& s) override {
    if (static_cast<int>(s.cycle) == step_error_at) return StepStatus::Error(42, "probe step error");
    return StepStatus::Ok();
  }

 private:
  void Hook(const std::string& name) {
    calls_->log.push_back(name);
    if (name == fail_in) throw std::runtime_error(name + " exploded");
  }
  Calls* calls_;
};

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ",") + s;
  return out;
}

}  // namespace

TEST(Lifecycle, NormalSequence) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  EXPECT_EQ(probe.State(), LifecycleState::kUnconfigured);
  ASSERT_TRUE(probe.Configure(YAML::Load("rate_hz: 200"), "<test>"));
  EXPECT_EQ(probe.State(), LifecycleState::kInactive);
  EXPECT_DOUBLE_EQ(probe.RateHz(), 200.0);
  ASSERT_TRUE(probe.Activate());
  EXPECT_EQ(probe.State(), LifecycleState::kActive);
  EXPECT_TRUE(probe.StepOnce({}).ok());
  ASSERT_TRUE(probe.Deactivate());
  ASSERT_TRUE(probe.Cleanup());
  EXPECT_EQ(probe.State(), LifecycleState::kUnconfigured);
  probe.Shutdown();
  EXPECT_EQ(probe.State(), LifecycleState::kFinalized);
  EXPECT_EQ(Join(calls.log), "configure,activate,deactivate,cleanup,shutdown");
}

TEST(Lifecycle, ShutdownFromActiveRunsEveryHook) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  ASSERT_TRUE(probe.Configure({}, "<test>"));
  ASSERT_TRUE(probe.Activate());
  probe.Shutdown();
  EXPECT_EQ(probe.State(), LifecycleState::kFinalized);
  EXPECT_EQ(Join(calls.log), "configure,activate,deactivate,cleanup,shutdown");
}

TEST(Lifecycle, BadParametersFailConfigureWithTheKey) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  EXPECT_FALSE(probe.Configure(YAML::Load("rate_hz: 5000"), "probe.yaml"));
  EXPECT_EQ(probe.State(), LifecycleState::kUnconfigured);  // OnError recovered
  EXPECT_NE(probe.LastError().find("probe.yaml:1: key 'rate_hz'"), std::string::npos) << probe.LastError();
  EXPECT_NE(probe.LastErrorCode(), 0);
  EXPECT_EQ(Join(calls.log), "error,cleanup");
}

TEST(Lifecycle, ThrowingHookGoesThroughErrorProcessing) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  probe.fail_in = "activate";
  ASSERT_TRUE(probe.Configure({}, "<test>"));
  EXPECT_FALSE(probe.Activate());
  EXPECT_EQ(probe.State(), LifecycleState::kUnconfigured);
  EXPECT_NE(probe.LastError().find("activate exploded"), std::string::npos);
  probe.fail_in.clear();
  ASSERT_TRUE(probe.Configure({}, "<test>"));  // can be configured again after recovery
}

TEST(Lifecycle, UnrecoverableErrorFinalizes) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  probe.recover = false;
  probe.step_error_at = 0;
  ASSERT_TRUE(probe.Configure({}, "<test>"));
  ASSERT_TRUE(probe.Activate());
  const StepStatus s = probe.StepOnce({});
  EXPECT_EQ(s.code, 42);
  EXPECT_EQ(probe.State(), LifecycleState::kFinalized);
  EXPECT_EQ(probe.LastErrorCode(), 42);
  EXPECT_NE(probe.LastError().find("probe step error"), std::string::npos);
}

TEST(Lifecycle, InvalidTransitionIsALogicError) {
  Calls calls;
  Probe probe({"probe", "probe", nullptr}, &calls);
  EXPECT_THROW(probe.Activate(), std::logic_error);
  EXPECT_THROW(probe.Deactivate(), std::logic_error);
}

TEST(Host, RunsComponentsAndReportsStatus) {
  testkit::ShmGuard shm;
  ComponentRegistry registry;
  demo::RegisterDemoComponents(registry);
  Participant monitor("monitor", testkit::IsolatedTransport());
  std::mutex mutex;
  std::map<std::string, alma::msg::ComponentStatus> statuses;
  Subscription<alma::msg::ComponentStatus> status_sub(monitor, kComponentStatusTopic, QosProfile::kStatus,
                                                      [&](const alma::msg::ComponentStatus& s) {
                                                        std::lock_guard<std::mutex> lock(mutex);
                                                        statuses[s.name().to_string()] = s;
                                                      });
  auto state_of = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = statuses.find(name);
    return it == statuses.end() ? -1 : static_cast<int>(it->second.state());
  };
  {
    Participant participant("host", testkit::IsolatedTransport());
    ComponentHost host(participant, registry);
    host.Add({"talker", "demo_talker", YAML::Load("rate_hz: 200\ntopic: /test/js"), "<test>", ""});
    auto& listener = dynamic_cast<demo::Listener&>(
        host.Add({"listener", "demo_listener", YAML::Load("topic: /test/js"), "<test>", ""}));
    host.Add({"broken", "demo_talker", YAML::Load("rate_hz: -3"), "broken.yaml", ""});
    host.Start();
    ASSERT_TRUE(testkit::WaitUntil([&] { return listener.Received() >= 100; })) << listener.Received();
    ASSERT_TRUE(testkit::WaitUntil([&] {
      return state_of("talker") == alma::msg::LIFECYCLE_ACTIVE && state_of("listener") == alma::msg::LIFECYCLE_ACTIVE;
    }));
    ASSERT_TRUE(testkit::WaitUntil([&] { return state_of("broken") == alma::msg::LIFECYCLE_FINALIZED; }));
    EXPECT_TRUE(host.AnyFailed());
    {
      std::lock_guard<std::mutex> lock(mutex);
      const auto& broken = statuses["broken"];
      EXPECT_NE(broken.error_code(), 0);
      EXPECT_NE(broken.last_error().to_string().find("broken.yaml"), std::string::npos)
          << broken.last_error().to_string();
      EXPECT_DOUBLE_EQ(statuses["talker"].rate_hz(), 200.0);
    }
    host.RequestStop();
    host.Join();
    EXPECT_TRUE(host.AllStopped());
    ASSERT_TRUE(testkit::WaitUntil([&] {
      return state_of("talker") == alma::msg::LIFECYCLE_FINALIZED &&
             state_of("listener") == alma::msg::LIFECYCLE_FINALIZED;
    }));
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_GT(statuses["talker"].cycles(), 100u);
    EXPECT_GT(statuses["talker"].pid(), 0u);
  }
}

TEST(Host, UnknownTypeAndDuplicateName) {
  ComponentRegistry registry;
  demo::RegisterDemoComponents(registry);
  Participant participant("host", testkit::IsolatedTransport());
  ComponentHost host(participant, registry);
  try {
    host.Add({"x", "no_such_type", {}, "<test>", ""});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("demo_talker"), std::string::npos) << e.what();
  }
  host.Add({"x", "demo_talker", {}, "<test>", ""});
  EXPECT_THROW(host.Add({"x", "demo_listener", {}, "<test>", ""}), std::invalid_argument);
}

namespace {
// Records the simulation times it is stepped at, and in which order relative to other recorders.
class SimTimeRecorder : public Component {
 public:
  SimTimeRecorder(const ComponentContext& c, double rate_hz, std::vector<std::string>* order, std::mutex* mutex)
      : Component(c), rate_hz_(rate_hz), order_(order), mutex_(mutex) {}
  std::vector<uint64_t> times;

 protected:
  void OnConfigure(const Params&) override { SetRate(rate_hz_); }
  StepStatus Step(const StepContext& s) override {
    std::lock_guard<std::mutex> lock(*mutex_);
    times.push_back(s.now_ns);
    order_->push_back(Name());
    return StepStatus::Ok();
  }

 private:
  double rate_hz_;
  std::vector<std::string>* order_;
  std::mutex* mutex_;
};
}  // namespace

// clock: sim — components are stepped in launch order at the simulation time of each due tick, and the host
// answers every tick on the lockstep topic once all of them are active.
TEST(Host, SimClockStepsInOrderAndAnswersEveryTick) {
  testkit::ShmGuard shm;
  Participant sim("fake_sim", testkit::IsolatedTransport());
  Publisher<alma::msg::SimClock> clock(sim, "/alma/sim/clock", QosProfile::kStatus);
  std::mutex ack_mutex;
  std::vector<uint64_t> acked;
  Subscription<alma::msg::SimClock> acks(sim, "/alma/sim/lockstep_ack", QosProfile::kState,
                                         [&](const alma::msg::SimClock& m) {
                                           std::lock_guard<std::mutex> lock(ack_mutex);
                                           if (FrameId(m.header()) == "control") acked.push_back(m.step());
                                         });
  std::mutex mutex;
  std::vector<std::string> order;
  Participant participant("control", testkit::IsolatedTransport());
  ComponentHost::Options options;
  options.lockstep_names = {"control"};
  ComponentRegistry registry;
  ComponentHost host(participant, registry, options);
  auto fast = std::make_unique<SimTimeRecorder>(ComponentContext{"fast", "rec", &participant}, 500.0, &order, &mutex);
  auto slow = std::make_unique<SimTimeRecorder>(ComponentContext{"slow", "rec", &participant}, 62.5, &order, &mutex);
  auto* fast_ptr = fast.get();
  auto* slow_ptr = slow.get();
  host.Add(std::move(slow), {}, "<test>", "sim");
  host.Add(std::move(fast), {}, "<test>", "sim");
  EXPECT_THROW(host.Add(std::make_unique<SimTimeRecorder>(ComponentContext{"bad", "rec", &participant}, 1.0, &order,
                                                         &mutex),
                        {}, "<test>", "wall"),
               std::invalid_argument);
  host.Start();
  ASSERT_TRUE(testkit::WaitUntil([&] { return acks.MatchedPublishers() > 0 && clock.MatchedSubscriptions() > 0; }));
  // Lockstep: tick k is sent again until the host answers it (it does not before both components are active).
  alma::msg::SimClock tick{};
  const int kTicks = 40;
  for (int k = 0; k < kTicks; ++k) {
    tick.sim_time_ns(static_cast<uint64_t>(k) * 1'000'000ull);
    tick.step(static_cast<uint64_t>(k));
    tick.step_size(0.001);
    ASSERT_TRUE(testkit::WaitUntil(
        [&] {
          clock.Publish(tick);
          std::lock_guard<std::mutex> lock(ack_mutex);
          return !acked.empty() && acked.back() == static_cast<uint64_t>(k);
        },
        testkit::kGenerousTimeout, std::chrono::milliseconds(30)))
        << "no answer for tick " << k << " (host received " << host.SimClockTicksReceived() << " ticks, sent "
        << host.SimClockAnswersSent() << " answers; fast " << LifecycleStateName(fast_ptr->State()) << ", slow "
        << LifecycleStateName(slow_ptr->State()) << "; clock subscribers " << clock.MatchedSubscriptions() << ")";
  }
  host.RequestStop();
  host.Join();
  std::lock_guard<std::mutex> lock(mutex);
  // 500 Hz: every second tick from the first answered one; 62.5 Hz: every 16th.
  ASSERT_FALSE(fast_ptr->times.empty());
  const uint64_t t0 = fast_ptr->times.front();
  for (size_t i = 0; i < fast_ptr->times.size(); ++i) EXPECT_EQ(fast_ptr->times[i], t0 + i * 2'000'000ull);
  ASSERT_FALSE(slow_ptr->times.empty());
  EXPECT_EQ(slow_ptr->times.front(), t0);
  for (size_t i = 0; i < slow_ptr->times.size(); ++i) EXPECT_EQ(slow_ptr->times[i], t0 + i * 16'000'000ull);
  EXPECT_EQ(fast_ptr->times.back(), (kTicks - 1) * 1'000'000ull - ((kTicks - 1) * 1'000'000ull - t0) % 2'000'000ull);
  // Launch order within a tick: slow (added first) before fast.
  ASSERT_GE(order.size(), 2u);
  EXPECT_EQ(order[0], "slow");
  EXPECT_EQ(order[1], "fast");
}
