// Closed-loop check of the estimator against the simulator's truth: holds ALMA C's standing pose with a joint PD
// (JointCommand, law (2.19)) and compares /alma/robot_state with /alma/sim/truth/robot at equal stamps.
// Run next to `alma launch` of sim + joint_driver + estimator (docs/estimator.md). Prints one JSON line.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

using namespace alma;

int main(int argc, char** argv) {
  const double duration = argc > 1 ? std::atof(argv[1]) : 8.0;
  std::FILE* csv = argc > 2 ? std::fopen(argv[2], "w") : nullptr;  // optional per-sample log
  runtime::Participant part("estimator_sim_compare");
  runtime::Publisher<msg::JointCommand> cmd_pub(part, "/alma/joint_command", runtime::QosProfile::kCommand);
  std::mutex mutex;
  std::map<uint64_t, msg::RobotState> truth;
  double sq_p[3] = {0, 0, 0}, sq_v[3] = {0, 0, 0}, max_p = 0, max_v = 0;
  long matched = 0, valid = 0, received = 0;
  double first_matched_s = -1.0;  // sim time of the first compared sample (late: the robot fell before the PD)
  runtime::Subscription<msg::RobotState> truth_sub(part, "/alma/sim/truth/robot", runtime::QosProfile::kSensor,
                                                   [&](const msg::RobotState& m) {
                                                     std::lock_guard<std::mutex> lock(mutex);
                                                     truth[m.header().stamp_ns()] = m;
                                                     if (truth.size() > 4000) truth.erase(truth.begin());
                                                   });
  runtime::Subscription<msg::RobotState> est_sub(
      part, "/alma/robot_state", runtime::QosProfile::kSensor, [&](const msg::RobotState& e) {
        std::lock_guard<std::mutex> lock(mutex);
        ++received;
        if (!e.valid()) return;
        ++valid;
        auto it = truth.find(e.header().stamp_ns());
        if (it == truth.end()) return;
        ++matched;
        if (first_matched_s < 0.0) first_matched_s = 1e-9 * static_cast<double>(e.header().stamp_ns());
        if (csv) {
          const auto& t = it->second;
          std::fprintf(csv, "%.4f %.5f %.5f %.5f %.5f %.5f %.5f %.4f %.4f %.4f %.4f %.4f %.4f %d%d%d%d %d%d%d%d\n",
                       1e-9 * e.header().stamp_ns(), e.base_position()[0], e.base_position()[1], e.base_position()[2],
                       t.base_position()[0], t.base_position()[1], t.base_position()[2], e.base_linear_velocity()[0],
                       e.base_linear_velocity()[1], e.base_linear_velocity()[2], t.base_linear_velocity()[0],
                       t.base_linear_velocity()[1], t.base_linear_velocity()[2], e.contact()[0], e.contact()[1],
                       e.contact()[2], e.contact()[3], t.contact()[0], t.contact()[1], t.contact()[2], t.contact()[3]);
        }
        double ep = 0, ev = 0;
        for (int i = 0; i < 3; ++i) {
          const double dp = e.base_position()[i] - it->second.base_position()[i];
          const double dv = e.base_linear_velocity()[i] - it->second.base_linear_velocity()[i];
          sq_p[i] += dp * dp;
          sq_v[i] += dv * dv;
          ep += dp * dp;
          ev += dv * dv;
        }
        max_p = std::max(max_p, std::sqrt(ep));
        max_v = std::max(max_v, std::sqrt(ev));
      });
  msg::JointCommand cmd{};
  for (int i = 0; i < 18; ++i) {
    cmd.mode()[i] = msg::JOINT_MODE_ACTIVE;
    const bool leg = i < 12;
    cmd.kp()[i] = leg ? 300.0 : 40.0;
    cmd.kd()[i] = leg ? 4.0 : 0.05;
  }
  for (int leg = 0; leg < 4; ++leg) {
    cmd.q_des()[3 * leg + 1] = leg < 2 ? 0.6 : -0.6;
    cmd.q_des()[3 * leg + 2] = leg < 2 ? -1.2 : 1.2;
  }
  cmd.q_des()[14] = 2.0;
  cmd.q_des()[16] = 0.6;
  const auto start = std::chrono::steady_clock::now();
  uint64_t seq = 0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < duration) {
    runtime::FillHeader(cmd.header(), runtime::SteadyNowNs(), seq++, "");
    cmd_pub.Publish(cmd);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::lock_guard<std::mutex> lock(mutex);
  if (csv) std::fclose(csv);
  const double n = matched > 0 ? static_cast<double>(matched) : 1.0;
  std::printf(
      "{\"first_matched_s\": %.3f, \"received\": %ld, \"valid\": %ld, \"matched\": %ld, "
      "\"rms_position_m\": [%.6g, %.6g, %.6g], "
      "\"rms_velocity_mps\": [%.6g, %.6g, %.6g], \"max_position_m\": %.6g, \"max_velocity_mps\": %.6g}\n",
      first_matched_s, received, valid, matched, std::sqrt(sq_p[0] / n), std::sqrt(sq_p[1] / n), std::sqrt(sq_p[2] / n),
      std::sqrt(sq_v[0] / n), std::sqrt(sq_v[1] / n), std::sqrt(sq_v[2] / n), max_p, max_v);
  return matched > 0 ? 0 : 1;
}
