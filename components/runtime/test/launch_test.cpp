// Process-level tests of the `alma` CLI: launch, topic, component, run, errors, clean shutdown, --help.
#include "alma/runtime/launch.hpp"
#include "alma/runtime/demo_components.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

using namespace alma::runtime;
namespace t = alma::runtime::testkit;

namespace {

const std::string kAlma = t::AlmaExecutable();
const std::string kLaunchDir = std::string(ALMA_SOURCE_DIR) + "/config/launch/";

std::string RunAlma(const std::vector<std::string>& args, int* rc = nullptr,
                std::chrono::milliseconds timeout = t::kGenerousTimeout) {
  std::vector<std::string> argv = {kAlma};
  argv.insert(argv.end(), args.begin(), args.end());
  std::string out;
  const int code = t::RunCommand(argv, &out, timeout);
  if (rc != nullptr) *rc = code;
  return out;
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = std::string(::testing::TempDir()) + name;
  std::ofstream(path) << text;
  return path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override { t::IsolatedDomainId(); }  // children inherit ALMA_DOMAIN_ID
  t::ShmGuard shm_;
};

}  // namespace

// Subcommand names listed under "Subcommands:" in a --help text.
std::vector<std::string> Subcommands(const std::string& help) {
  std::vector<std::string> names;
  const auto start = help.find("Subcommands:");
  if (start == std::string::npos) return names;
  std::istringstream lines(help.substr(start));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    if (line.empty()) break;
    if (line.size() < 3 || line[0] != ' ' || line[2] == ' ') continue;  // continuation of a description
    names.push_back(line.substr(2, line.find(' ', 2) - 2));
  }
  return names;
}

TEST_F(LaunchTest, EveryCommandHasHelp) {
  // Walks the whole command tree (every component's commands, not only the runtime's).
  std::vector<std::vector<std::string>> pending = {{}};
  std::set<std::string> seen;
  while (!pending.empty()) {
    std::vector<std::string> command = pending.back();
    pending.pop_back();
    std::vector<std::string> args = command;
    args.push_back("--help");
    int rc = -1;
    const std::string out = RunAlma(args, &rc);
    std::string joined = "alma";
    for (const auto& a : command) joined += " " + a;
    seen.insert(joined);
    EXPECT_EQ(rc, 0) << joined << " --help\n" << out;
    EXPECT_TRUE(Contains(out, "Usage:")) << joined << " --help\n" << out;
    if (command.size() < 3) {
      for (const auto& sub : Subcommands(out)) {
        auto next = command;
        next.push_back(sub);
        pending.push_back(next);
      }
    }
  }
  for (const char* expected : {"alma launch", "alma run", "alma topic list", "alma topic echo", "alma topic hz",
                               "alma component list", "alma component types", "alma bench dds"}) {
    EXPECT_EQ(seen.count(expected), 1u) << expected << " not found in the help tree";
  }
}

TEST_F(LaunchTest, LaunchTopicsComponentsAndCleanStop) {
  const std::string log = std::string(::testing::TempDir()) + "launch_test.log";
  t::ChildProcess launch({kAlma, "launch", kLaunchDir + "demo_talker_listener.yaml"}, log);

  // alma topic list shows the topics of the running launch.
  std::string topics;
  ASSERT_TRUE(t::WaitUntil([&] {
    topics = RunAlma({"topic", "list", "-t"});
    return Contains(topics, "/alma/demo/joint_state [alma::msg::JointState]") &&
           Contains(topics, "/alma/component_status [alma::msg::ComponentStatus]");
  }, std::chrono::seconds(60), std::chrono::milliseconds(200))) << topics << "\n" << ReadFile(log);

  std::string components;
  ASSERT_TRUE(t::WaitUntil([&] {
    components = RunAlma({"component", "list"});
    return Contains(components, "talker") && Contains(components, "listener") &&
           Contains(components, "demo_talker") && !Contains(components, "inactive") && Contains(components, "active");
  }, std::chrono::seconds(60), std::chrono::milliseconds(200))) << components;

  int rc = -1;
  const std::string echo = RunAlma({"topic", "echo", "/alma/demo/joint_state", "-n", "2", "--timeout", "30"}, &rc);
  EXPECT_EQ(rc, 0) << echo;
  EXPECT_TRUE(Contains(echo, "\"q\"")) << echo;
  EXPECT_TRUE(Contains(echo, "---")) << echo;

  const std::string hz = RunAlma({"topic", "hz", "/alma/demo/joint_state", "--duration", "4"}, &rc);
  EXPECT_EQ(rc, 0) << hz;
  EXPECT_TRUE(Contains(hz, "average rate:")) << hz;

  launch.Signal(SIGTERM);
  EXPECT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadFile(log);
  const std::string out = ReadFile(log);
  EXPECT_TRUE(Contains(out, "process talker_process")) << out;
  EXPECT_FALSE(Contains(out, "killing")) << out;
  EXPECT_TRUE(shm_.NewZombies().empty());
}

TEST_F(LaunchTest, CleanExitLeavesNoSharedMemory) {
  // `alma run` does not clean up after itself: what a clean exit leaves behind would show here.
  int rc = -1;
  const std::string out = RunAlma({"run", "demo_talker", "--duration", "3"}, &rc, std::chrono::seconds(60));
  EXPECT_EQ(rc, 0) << out;
  const auto zombies = shm_.NewZombies();
  EXPECT_TRUE(zombies.empty()) << zombies.size() << " files left, first: " << (zombies.empty() ? "" : zombies[0]);
}

TEST_F(LaunchTest, ComposedAndSeparateProcessesTogether) {
  // listener_remote (own process) fails its step if it receives less than 100 Hz from the composed talker.
  int rc = -1;
  const std::string out =
      RunAlma({"launch", kLaunchDir + "demo_composed.yaml", "--duration", "9"}, &rc, std::chrono::seconds(120));
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(Contains(out, "listener_remote")) << out;
}

TEST_F(LaunchTest, FailingComponentStopsTheLaunch) {
  // Nobody publishes on /nothing: the listener's rate check fails after its warm-up, its process exits 1 and
  // the launcher stops the rest and exits non-zero.
  const std::string file = WriteFile("failing.yaml",
                                     "components:\n"
                                     "  - {name: talker, type: demo_talker}\n"
                                     "  - {name: starving, type: demo_listener, params: {topic: /nothing, "
                                     "min_rate_hz: 10, warmup_s: 1}}\n");
  int rc = -1;
  const std::string out = RunAlma({"launch", file}, &rc, std::chrono::seconds(120));
  EXPECT_EQ(rc, 1) << out;
  EXPECT_TRUE(Contains(out, "received rate below min_rate_hz")) << out;
  EXPECT_TRUE(Contains(out, "process starving failed")) << out;
}

TEST_F(LaunchTest, BadLaunchFilesNameFileKeyAndExpectation) {
  struct Case {
    std::string yaml, expect;
  };
  const std::vector<Case> cases = {
      {"components:\n  - {name: a, type: demo_talker, params: {rate_hz: 0}}\n",
       "bad.yaml:2: key 'components[0].params.rate_hz': expected a number in [0.1, 5000], got 0 (out of range)"},
      {"components:\n  - {name: a, type: demo_talker, params: {rate: 10}}\n",
       "bad.yaml:2: unknown key 'components[0].params.rate'"},
      {"components:\n  - {name: a, type: demo_talker, params: {rate_hz: fast}}\n",
       "key 'components[0].params.rate_hz': expected a number in [0.1, 5000], got 'fast'"},
      {"components:\n  - {name: a, type: warp_drive}\n", "unknown component type 'warp_drive'"},
      {"components:\n  - {type: demo_talker}\n", "missing required key 'components[0].name'"},
      {"processes:\n  - name: p\n    components:\n      - {name: a, type: demo_talker}\n    colour: red\n",
       "bad.yaml:5: unknown key 'processes[0].colour'"},
      {"transport: {domain_id: 500}\ncomponents:\n  - {name: a, type: demo_talker}\n",
       "key 'transport.domain_id': expected an integer in [0, 232], got 500"},
      {"components:\n  - {name: a, type: demo_talker}\n  - {name: a, type: demo_listener}\n",
       "duplicate component name 'a'"},
      {"components:\n  - {name: a, type: demo_talker, params_file: missing.yaml}\n", "cannot open"},
      {"launch: []\n", "unknown key 'launch'"},
  };
  for (const auto& c : cases) {
    const std::string file = WriteFile("bad.yaml", c.yaml);
    int rc = -1;
    const std::string out = RunAlma({"launch", file}, &rc);
    EXPECT_EQ(rc, 2) << c.yaml << out;
    EXPECT_TRUE(Contains(out, c.expect)) << "expected '" << c.expect << "' in:\n" << out;
  }
  // A parameter file referenced by the launch file is named in its own errors.
  const std::string params = WriteFile("listener_params.yaml", "topic: /x\nmin_rate_hz: -1\n");
  const std::string file = WriteFile("bad.yaml", "components:\n  - {name: l, type: demo_listener, params_file: " +
                                                     params + "}\n");
  int rc = -1;
  const std::string out = RunAlma({"launch", file}, &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_TRUE(Contains(out, "listener_params.yaml:2: key 'min_rate_hz'")) << out;
}

TEST_F(LaunchTest, ShippedLaunchFilesAreValid) {
  for (const char* name : {"demo_talker_listener.yaml", "demo_composed.yaml"}) {
    int rc = -1;
    const std::string out = RunAlma({"launch", kLaunchDir + name, "--check"}, &rc);
    EXPECT_EQ(rc, 0) << name << "\n" << out;
    EXPECT_TRUE(Contains(out, "launch file OK")) << out;
  }
}

TEST_F(LaunchTest, BenchDdsPrintsTheJson) {
  int rc = -1;
  const std::string out = RunAlma({"bench", "dds", "--json", "--samples", "200", "--warmup", "20"}, &rc,
                              std::chrono::seconds(180));
  ASSERT_EQ(rc, 0) << out;
  for (const char* key : {"\"runtime_us\"", "\"raw_us\"", "\"median\"", "\"p99\"", "\"ratio_median\""}) {
    EXPECT_TRUE(Contains(out, key)) << out;
  }
}

TEST_F(LaunchTest, CrashedChildIsReportedAndItsSharedMemoryRemoved) {
  const std::string log = std::string(::testing::TempDir()) + "crash_test.log";
  t::ChildProcess launch({kAlma, "launch", kLaunchDir + "demo_talker_listener.yaml"}, log);
  // The launcher prints "[launch] process talker_process pid N: ...".
  pid_t talker = -1;
  ASSERT_TRUE(t::WaitUntil([&] {
    const std::string out = ReadFile(log);
    const auto pos = out.find("process talker_process pid ");
    if (pos == std::string::npos) return false;
    talker = static_cast<pid_t>(std::atol(out.c_str() + pos + std::strlen("process talker_process pid ")));
    return talker > 0;
  })) << ReadFile(log);
  // Let it create its DDS entities (its status appears), then kill it without any chance to clean up.
  ASSERT_TRUE(t::WaitUntil([&] { return Contains(RunAlma({"component", "list"}), "talker"); },
                           std::chrono::seconds(60), std::chrono::milliseconds(200)));
  ASSERT_GT(talker, 0);
  kill(talker, SIGKILL);
  EXPECT_EQ(launch.Wait(std::chrono::seconds(60)), 1) << ReadFile(log);
  const std::string out = ReadFile(log);
  EXPECT_TRUE(Contains(out, "process talker_process (pid " + std::to_string(talker) + ") exited with code 137")) << out;
  EXPECT_TRUE(Contains(out, "stopping every process")) << out;
  EXPECT_TRUE(shm_.NewZombies().empty()) << "the launcher left the crashed process's segments";
}
