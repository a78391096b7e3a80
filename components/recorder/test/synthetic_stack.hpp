#pragma once
// The stack's traffic without the stack (tests and the validation script): JointState, Imu, JointCommand and
// RobotState at 1 kHz, MpcPlan (large, ~62 Hz), ObjectState (100 Hz), ComponentStatus (2 Hz), each with its
// project QoS profile and a per-topic header.seq from 0, counting what DDS accepted.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <thread>

namespace alma::recorder::testing {

class SyntheticStack {
 public:
  explicit SyntheticStack(runtime::Participant& p)
      : js_(p, "/alma/joint_state", runtime::QosProfile::kSensor),
        imu_(p, "/alma/imu", runtime::QosProfile::kSensor),
        cmd_(p, "/alma/joint_command", runtime::QosProfile::kCommand),
        rs_(p, "/alma/robot_state", runtime::QosProfile::kState),
        plan_(p, "/alma/mpc_plan", runtime::QosProfile::kPlan),
        obj_(p, "/alma/object_state", runtime::QosProfile::kState),
        status_(p, "/alma/component_status", runtime::QosProfile::kStatus) {
    plan_msg_.nodes(100);
    plan_msg_.nx(40);
    plan_msg_.nu(52);
    plan_msg_.x().resize(100 * 40);
    plan_msg_.u().resize(100 * 52);
    plan_msg_.has_gains(true);
    plan_msg_.gain_nodes(16);
    plan_msg_.gains().resize(16 * 52 * 40);
    status_msg_.name("synthetic");
    status_msg_.type("test");
  }

  static std::vector<std::string> Topics() {
    return {"/alma/joint_state", "/alma/imu", "/alma/joint_command", "/alma/robot_state",
            "/alma/mpc_plan", "/alma/object_state", "/alma/component_status"};
  }

  /// True when every writer matched at least one reader (the recorder's).
  bool Matched() const {
    return js_.MatchedSubscriptions() > 0 && imu_.MatchedSubscriptions() > 0 && cmd_.MatchedSubscriptions() > 0 &&
           rs_.MatchedSubscriptions() > 0 && plan_.MatchedSubscriptions() > 0 && obj_.MatchedSubscriptions() > 0 &&
           status_.MatchedSubscriptions() > 0;
  }

  /// Publishes for `seconds` on absolute 1 ms deadlines; `tick(k)` runs after tick k was published.
  void Run(double seconds, const std::function<void(uint64_t)>& tick = {}) {
    const uint64_t t0 = runtime::SteadyNowNs();
    const uint64_t steps = static_cast<uint64_t>(seconds * 1000.0);
    for (uint64_t k = 0; k < steps; ++k) {
      const uint64_t deadline = t0 + k * 1'000'000ull;
      timespec ts{static_cast<time_t>(deadline / 1000000000ull), static_cast<long>(deadline % 1000000000ull)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      Step(k);
      if (tick) tick(k);
    }
  }

  std::map<std::string, uint64_t> sent;     ///< per topic: samples DDS accepted (header.seq 0..sent-1)
  std::map<std::string, uint64_t> refused;  ///< per topic: Publish() calls DDS refused (a loss at the writer)

 private:
  template <class P, class M>
  void Send(P& pub, M& msg, const char* topic, uint64_t stamp, const char* frame) {
    uint64_t& n = sent[topic];
    uint64_t& r = refused[topic];
    runtime::FillHeader(msg.header(), stamp, n, frame);
    if (pub.Publish(msg)) {
      ++n;
    } else {
      ++r;
    }
  }

  void Step(uint64_t k) {
    const uint64_t stamp = runtime::WallNowNs();
    const double s = 1e-3 * static_cast<double>(k);
    for (int i = 0; i < 18; ++i) js_msg_.q()[i] = 0.3 * std::sin(s + i);
    imu_msg_.orientation() = {0.0, 0.0, std::sin(0.1 * s), std::cos(0.1 * s)};
    imu_msg_.linear_acceleration() = {0.0, 0.0, 9.81 + 0.01 * std::sin(10 * s)};
    imu_msg_.orientation_valid(true);
    for (int i = 0; i < 18; ++i) cmd_msg_.q_des()[i] = js_msg_.q()[i];
    rs_msg_.base_position()[2] = 0.5 + 0.01 * std::sin(s);
    rs_msg_.base_orientation()[3] = 1.0;
    rs_msg_.valid(true);
    Send(js_, js_msg_, "/alma/joint_state", stamp, "base");
    Send(imu_, imu_msg_, "/alma/imu", stamp, "imu");
    Send(cmd_, cmd_msg_, "/alma/joint_command", stamp, "");
    Send(rs_, rs_msg_, "/alma/robot_state", stamp, "world");
    if (k % 16 == 0) {
      for (size_t i = 0; i < plan_msg_.x().size(); ++i) plan_msg_.x()[i] = std::sin(s + 1e-3 * static_cast<double>(i));
      for (size_t i = 0; i < plan_msg_.u().size(); ++i) plan_msg_.u()[i] = std::cos(s + 1e-3 * static_cast<double>(i));
      for (size_t i = 0; i < plan_msg_.gains().size(); i += 5) plan_msg_.gains()[i] = s;
      Send(plan_, plan_msg_, "/alma/mpc_plan", stamp, "world");
    }
    if (k % 10 == 0) {
      obj_msg_.count(1);
      obj_msg_.objects()[0].nq(1);
      obj_msg_.objects()[0].q()[0] = 0.5 * s;
      Send(obj_, obj_msg_, "/alma/object_state", stamp, "world");
    }
    if (k % 500 == 0) {
      status_msg_.cycles(k);
      Send(status_, status_msg_, "/alma/component_status", stamp, "");
    }
  }

  runtime::Publisher<msg::JointState> js_;
  runtime::Publisher<msg::Imu> imu_;
  runtime::Publisher<msg::JointCommand> cmd_;
  runtime::Publisher<msg::RobotState> rs_;
  runtime::Publisher<msg::MpcPlan> plan_;
  runtime::Publisher<msg::ObjectState> obj_;
  runtime::Publisher<msg::ComponentStatus> status_;
  msg::JointState js_msg_{};
  msg::Imu imu_msg_{};
  msg::JointCommand cmd_msg_{};
  msg::RobotState rs_msg_{};
  msg::MpcPlan plan_msg_{};
  msg::ObjectState obj_msg_{};
  msg::ComponentStatus status_msg_{};
};

}  // namespace alma::recorder::testing
