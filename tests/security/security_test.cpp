// DDS Security profile: an allowed pair communicates; an unauthenticated participant (no security, or an identity
// from another CA) and an authenticated identity without permission can neither read nor publish protected topics.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/security.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

namespace fs = std::filesystem;
using namespace alma::runtime;
using alma::msg::JointCommand;
using alma::msg::JointState;
using alma::msg::TaskReference;

namespace {

constexpr uint64_t kIntruderSeq = 999999;  // header.seq of every message an intruder sends

fs::path g_dir;    // the stack's security directory
fs::path g_rogue;  // a second, unrelated CA with the same identity names

TransportConfig Secure(const std::string& identity, const fs::path& dir = g_dir) {
  TransportConfig t = testkit::IsolatedTransport();
  t.security.dir = dir.string();
  t.security.identity = identity;
  return t;
}

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path root = fs::temp_directory_path() / ("alma_security_test_" + std::to_string(::getpid()));
    g_dir = root / "stack";
    g_rogue = root / "rogue";
    SecurityInitOptions o;
    o.out_dir = g_dir.string();
    GenerateSecurityDir(o);
    o.out_dir = g_rogue.string();
    o.identities = {{"wbc", {"/alma/joint_command"}, {"*"}}};  // the rogue grants itself everything it tries
    GenerateSecurityDir(o);
  }
  static void TearDownTestSuite() { fs::remove_all(g_dir.parent_path()); }

  testkit::ShmGuard shm_;
};

// Publishes `msg` from a thread at 200 Hz until stopped.
template <class T>
class Pump {
 public:
  Pump(Publisher<T>& pub, T msg) : thread_([this, &pub, msg]() mutable {
      while (!stop_) {
        pub.Publish(msg);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }) {}
  ~Pump() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(SecurityTest, GeneratedDirectoryHasEveryIdentity) {
  for (const auto& p : DefaultPermissions()) {
    SecurityConfig c{g_dir.string(), p.identity};
    EXPECT_NO_THROW(SecurityFilesFor(c)) << p.identity;
    std::ifstream xml(g_dir / p.identity / "permissions.xml");
    std::string text((std::istreambuf_iterator<char>(xml)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("<subject_name>CN=" + p.identity + ",O=alma</subject_name>"), std::string::npos);
  }
  try {
    SecurityFilesFor({g_dir.string(), "nobody"});
    FAIL() << "unknown identity accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no identity 'nobody'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SecurityFilesFor({g_dir.string(), ""}), std::invalid_argument);
  EXPECT_THROW(Participant("p", Secure("nobody")), std::invalid_argument);
}

TEST_F(SecurityTest, AllowedPairCommunicatesBothWays) {
  Participant wbc("wbc", Secure("wbc"));
  Participant driver("joint_driver", Secure("joint_driver"));
  Publisher<JointCommand> cmd_pub(wbc, "/alma/joint_command", QosProfile::kCommand);
  Subscription<JointCommand> cmd_sub(driver, "/alma/joint_command", QosProfile::kCommand);
  Publisher<JointState> state_pub(driver, "/alma/joint_state", QosProfile::kSensor);
  Subscription<JointState> state_sub(wbc, "/alma/joint_state", QosProfile::kSensor);
  JointCommand cmd{};
  cmd.kd()[3] = 2.5;
  JointState js{};
  js.q()[1] = 0.75;
  Pump<JointCommand> p1(cmd_pub, cmd);
  Pump<JointState> p2(state_pub, js);
  ASSERT_TRUE(testkit::WaitUntil([&] { return cmd_sub.Count() >= 5 && state_sub.Count() >= 5; }))
      << "commands " << cmd_sub.Count() << ", states " << state_sub.Count();
  JointCommand got{};
  ASSERT_TRUE(cmd_sub.Latest(got));
  EXPECT_EQ(got.kd()[3], 2.5);
  JointState got_js{};
  ASSERT_TRUE(state_sub.Latest(got_js));
  EXPECT_EQ(got_js.q()[1], 0.75);
}

// An intruder (`make` builds its participant) subscribes and publishes JointCommand next to the secured pair.
void ExpectIntruderIsolated(const std::function<std::unique_ptr<Participant>()>& make) {
  Participant wbc("wbc", Secure("wbc"));
  Participant driver("joint_driver", Secure("joint_driver"));
  std::atomic<int> intruder_samples{0};
  Subscription<JointCommand> cmd_sub(driver, "/alma/joint_command", QosProfile::kCommand,
                                     [&](const JointCommand& m) {
                                       if (m.header().seq() == kIntruderSeq) ++intruder_samples;
                                     });
  std::unique_ptr<Participant> intruder = make();
  std::atomic<int> stolen{0};  // JointCommands the intruder read that it did not send itself
  Subscription<JointCommand> spy(*intruder, "/alma/joint_command", QosProfile::kCommand,
                                 [&](const JointCommand& m) {
                                   if (m.header().seq() != kIntruderSeq) ++stolen;
                                 });
  Subscription<JointState> spy_state(*intruder, "/alma/joint_state", QosProfile::kSensor);
  Publisher<JointCommand> forged_pub(*intruder, "/alma/joint_command", QosProfile::kCommand);
  JointCommand forged{};
  forged.header().seq(kIntruderSeq);
  Pump<JointCommand> forger(forged_pub, forged);

  // Positive control: the secured pair communicates while the intruder is there.
  Publisher<JointCommand> cmd_pub(wbc, "/alma/joint_command", QosProfile::kCommand);
  Publisher<JointState> state_pub(driver, "/alma/joint_state", QosProfile::kSensor);
  JointCommand cmd{};
  Pump<JointCommand> p1(cmd_pub, cmd);
  Pump<JointState> p2(state_pub, JointState{});
  ASSERT_TRUE(testkit::WaitUntil([&] { return cmd_sub.Count() >= 20; })) << "secured pair: " << cmd_sub.Count();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // discovery with the intruder had its chance
  EXPECT_GT(spy.Count(), 0u);  // the intruder's reader works: it sees its own forged commands
  EXPECT_EQ(stolen.load(), 0) << "the intruder read the WBC's JointCommand";
  EXPECT_EQ(spy_state.Count(), 0u) << "the intruder read JointState";
  EXPECT_EQ(intruder_samples.load(), 0) << "the joint driver accepted a forged JointCommand";
  EXPECT_EQ(forged_pub.MatchedSubscriptions(), 1u);  // its own reader only
  EXPECT_EQ(cmd_pub.MatchedSubscriptions(), 1u);     // only the joint driver matched the WBC's writer
  EXPECT_EQ(cmd_sub.MatchedPublishers(), 1u);        // only the WBC matched the joint driver's reader
}

TEST_F(SecurityTest, UnauthenticatedParticipantCanNeitherReadNorPublish) {
  ExpectIntruderIsolated([] { return std::make_unique<Participant>("intruder", testkit::IsolatedTransport()); });
}

TEST_F(SecurityTest, IdentityFromAnotherCaCanNeitherReadNorPublish) {
  // A valid-looking "wbc" whose certificate and permissions are signed by an unrelated CA.
  ExpectIntruderIsolated([] { return std::make_unique<Participant>("rogue_wbc", Secure("wbc", g_rogue)); });
}

TEST_F(SecurityTest, AuthenticatedIdentityWithoutPermissionCanNeitherReadNorPublish) {
  Participant planner("planner", Secure("planner"));
  // DataWriter/DataReader creation is refused by the access-control plugin.
  EXPECT_THROW(Publisher<JointCommand>(planner, "/alma/joint_command", QosProfile::kCommand), std::runtime_error);
  EXPECT_THROW(Subscription<JointCommand>(planner, "/alma/joint_command", QosProfile::kCommand), std::runtime_error);
  EXPECT_THROW(Publisher<JointState>(planner, "/alma/joint_state", QosProfile::kSensor), std::runtime_error);
  EXPECT_THROW(Publisher<TaskReference>(planner, "/alma/task_reference", QosProfile::kPlan), std::runtime_error);
  Participant estimator("estimator", Secure("estimator"));
  EXPECT_THROW(Publisher<JointCommand>(estimator, "/alma/joint_command", QosProfile::kCommand), std::runtime_error);
  EXPECT_NO_THROW(Subscription<JointCommand>(estimator, "/alma/joint_command", QosProfile::kCommand));
  // Unprotected topics stay usable by every authenticated identity.
  EXPECT_NO_THROW(Publisher<alma::msg::MpcPlan>(planner, "/alma/mpc_plan", QosProfile::kPlan));
}

TEST_F(SecurityTest, PermissionsOfAnotherIdentityAreRejected) {
  // planner's certificate with the WBC's (validly signed) permissions: the subject does not match.
  const fs::path evil = g_dir.parent_path() / "evil";
  fs::create_directories(evil / "planner");
  for (const char* f : {"ca.cert.pem", "governance.p7s"}) fs::copy_file(g_dir / f, evil / f);
  for (const char* f : {"cert.pem", "key.pem"}) fs::copy_file(g_dir / "planner" / f, evil / "planner" / f);
  fs::copy_file(g_dir / "wbc" / "permissions.p7s", evil / "planner" / "permissions.p7s");
  EXPECT_THROW(Participant("planner", Secure("planner", evil)), std::runtime_error);
}

TEST_F(SecurityTest, OperatorPublishesTaskReferenceAndReadsEverything) {
  Participant op("operator", Secure("operator"));
  Participant planner("planner", Secure("planner"));
  Participant wbc("wbc", Secure("wbc"));
  Publisher<TaskReference> task_pub(op, "/alma/task_reference", QosProfile::kPlan);
  Subscription<TaskReference> task_sub(planner, "/alma/task_reference", QosProfile::kPlan);
  Subscription<JointCommand> cmd_spy(op, "/alma/joint_command", QosProfile::kCommand);
  Publisher<JointCommand> cmd_pub(wbc, "/alma/joint_command", QosProfile::kCommand);
  Pump<TaskReference> p1(task_pub, TaskReference{});
  Pump<JointCommand> p2(cmd_pub, JointCommand{});
  EXPECT_TRUE(testkit::WaitUntil([&] { return task_sub.Count() >= 3 && cmd_spy.Count() >= 3; }))
      << "task references " << task_sub.Count() << ", commands read by the operator " << cmd_spy.Count();
  EXPECT_THROW(Publisher<JointCommand>(op, "/alma/joint_command", QosProfile::kCommand), std::runtime_error);
}

}  // namespace
