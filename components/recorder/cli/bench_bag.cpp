// `alma bench bag`: sustained recording of the stack's 1 kHz topics plus a large MpcPlan, against a plain
// sequential file write on the same disk in the same run.
#include "alma/cli/registry.hpp"
#include "alma/recorder/dds.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"

#include <nlohmann/json.hpp>

#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

namespace {

using alma::runtime::Publisher;
using alma::runtime::QosProfile;

void SleepUntil(uint64_t ns) {
  timespec ts{static_cast<time_t>(ns / 1000000000ull), static_cast<long>(ns % 1000000000ull)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

double PlainWriteMbPerS(const std::string& path, size_t megabytes) {
  std::vector<uint8_t> block(1u << 20);
  for (size_t i = 0; i < block.size(); ++i) block[i] = static_cast<uint8_t>(i * 2654435761u >> 13);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error("cannot create '" + path + "'");
  const uint64_t t0 = alma::runtime::SteadyNowNs();
  for (size_t i = 0; i < megabytes; ++i) {
    block[0] = static_cast<uint8_t>(i);
    if (std::fwrite(block.data(), 1, block.size(), f) != block.size()) {
      std::fclose(f);
      throw std::runtime_error("cannot write '" + path + "'");
    }
  }
  std::fflush(f);
  fdatasync(fileno(f));
  const uint64_t t1 = alma::runtime::SteadyNowNs();
  std::fclose(f);
  std::remove(path.c_str());
  return static_cast<double>(megabytes) / (1e-9 * static_cast<double>(t1 - t0));
}

void AddBenchBag(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("bag", "Recorder throughput: 4 topics at 1 kHz + MpcPlan at 60 Hz, vs a plain file write");
  auto json = std::make_shared<bool>(false);
  auto seconds = std::make_shared<double>(5.0);
  auto dir = std::make_shared<std::string>(std::filesystem::temp_directory_path().string());
  auto compression = std::make_shared<std::string>("zstd");
  auto plan_nodes = std::make_shared<int>(100);
  cmd->add_flag("--json", *json, "Print {messages_per_s, mb_per_s, plain_write_mb_per_s, lost}");
  cmd->add_option("--seconds", *seconds, "Publishing time")->capture_default_str()->check(CLI::Range(0.5, 600.0));
  cmd->add_option("--dir", *dir, "Directory of the bag and of the plain-write file (same disk)")->capture_default_str();
  cmd->add_option("--compression", *compression, "zstd, lz4 or none")->capture_default_str();
  cmd->add_option("--plan-nodes", *plan_nodes, "MpcPlan nodes (nx 40, nu 52, 16 gain nodes)")->capture_default_str()
      ->check(CLI::Range(1, 200));
  cmd->callback([=] {
    if (getenv("ALMA_DOMAIN_ID") == nullptr) {
      const std::string d = std::to_string(150 + static_cast<int>(getpid() % 80));
      setenv("ALMA_DOMAIN_ID", d.c_str(), 1);
    }
    const std::string bag = *dir + "/alma_bench_bag_" + std::to_string(getpid()) + ".mcap";
    try {
      alma::recorder::RecorderOptions options;
      options.path = bag;
      options.all = true;
      options.writer.compression = alma::recorder::mcap::CompressionFromName(*compression);
      alma::recorder::Recorder recorder(options);
      alma::runtime::Participant participant("alma_bench_bag");
      Publisher<alma::msg::JointState> js(participant, "/alma/joint_state", QosProfile::kSensor);
      Publisher<alma::msg::Imu> imu(participant, "/alma/imu", QosProfile::kSensor);
      Publisher<alma::msg::JointCommand> cmd_pub(participant, "/alma/joint_command", QosProfile::kCommand);
      Publisher<alma::msg::RobotState> rs(participant, "/alma/robot_state", QosProfile::kState);
      Publisher<alma::msg::MpcPlan> plan(participant, "/alma/mpc_plan", QosProfile::kPlan);
      // Discovery: the recorder must have a reader on every topic before the clock starts.
      const uint64_t wait_end = alma::runtime::SteadyNowNs() + 20'000'000'000ull;
      while (alma::runtime::SteadyNowNs() < wait_end &&
             (js.MatchedSubscriptions() == 0 || imu.MatchedSubscriptions() == 0 || cmd_pub.MatchedSubscriptions() == 0 ||
              rs.MatchedSubscriptions() == 0 || plan.MatchedSubscriptions() == 0)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::this_thread::sleep_for(std::chrono::seconds(1));  // the recorder's side of the matching
      alma::msg::JointState m_js{};
      alma::msg::Imu m_imu{};
      alma::msg::JointCommand m_cmd{};
      alma::msg::RobotState m_rs{};
      alma::msg::MpcPlan m_plan{};
      const uint32_t nx = 40, nu = 52, nodes = static_cast<uint32_t>(*plan_nodes);
      m_plan.nodes(nodes);
      m_plan.nx(nx);
      m_plan.nu(nu);
      m_plan.x().resize(nodes * nx);
      m_plan.u().resize(nodes * nu);
      m_plan.has_gains(true);
      m_plan.gain_nodes(16);
      m_plan.gains().resize(16 * nu * nx);
      uint64_t sent_fast = 0, sent_plan = 0;
      const uint64_t period = 1'000'000;  // 1 kHz
      const uint64_t t0 = alma::runtime::SteadyNowNs();
      const uint64_t steps = static_cast<uint64_t>(*seconds * 1000.0);
      for (uint64_t k = 0; k < steps; ++k) {
        SleepUntil(t0 + k * period);
        const uint64_t now = alma::runtime::WallNowNs();
        const double s = 1e-3 * static_cast<double>(k);
        for (int i = 0; i < 18; ++i) m_js.q()[i] = std::sin(s + i);
        alma::runtime::FillHeader(m_js.header(), now, k, "base");
        alma::runtime::FillHeader(m_imu.header(), now, k, "imu");
        alma::runtime::FillHeader(m_cmd.header(), now, k, "");
        alma::runtime::FillHeader(m_rs.header(), now, k, "world");
        m_imu.angular_velocity()[0] = std::cos(s);
        m_rs.base_position()[2] = 0.5 + 0.01 * std::sin(s);
        sent_fast += js.Publish(m_js) + imu.Publish(m_imu) + cmd_pub.Publish(m_cmd) + rs.Publish(m_rs);
        if (k % 16 == 0) {  // ~60 Hz
          for (size_t i = 0; i < m_plan.x().size(); ++i) m_plan.x()[i] = std::sin(s + 0.01 * static_cast<double>(i));
          for (size_t i = 0; i < m_plan.u().size(); ++i) m_plan.u()[i] = std::cos(s + 0.02 * static_cast<double>(i));
          for (size_t i = 0; i < m_plan.gains().size(); i += 7) m_plan.gains()[i] = s;
          alma::runtime::FillHeader(m_plan.header(), now, sent_plan, "world");
          sent_plan += plan.Publish(m_plan);
        }
      }
      const uint64_t t1 = alma::runtime::SteadyNowNs();
      const uint64_t sent = sent_fast + sent_plan;
      const uint64_t drain_end = alma::runtime::SteadyNowNs() + 5'000'000'000ull;
      auto received = [&] {
        uint64_t n = 0;
        for (const auto& st : recorder.Stats()) n += st.received;
        return n;
      };
      while (received() < sent && alma::runtime::SteadyNowNs() < drain_end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      recorder.Stop();
      const double elapsed = 1e-9 * static_cast<double>(t1 - t0);
      const uint64_t written = recorder.Written();
      const double file_mb = static_cast<double>(std::filesystem::file_size(bag)) / (1024.0 * 1024.0);
      std::remove(bag.c_str());
      const double plain = PlainWriteMbPerS(*dir + "/alma_bench_plain_" + std::to_string(getpid()) + ".bin", 256);
      const uint64_t lost = sent > written ? sent - written : 0;
      if (*json) {
        nlohmann::ordered_json out = {{"messages_per_s", static_cast<double>(written) / elapsed},
                                      {"mb_per_s", file_mb / elapsed},
                                      {"plain_write_mb_per_s", plain},
                                      {"lost", lost}};
        std::cout << out.dump() << std::endl;
      } else {
        std::printf("published %llu messages in %.2f s (%llu MpcPlan), recorded %llu, lost %llu\n",
                    static_cast<unsigned long long>(sent), elapsed, static_cast<unsigned long long>(sent_plan),
                    static_cast<unsigned long long>(written), static_cast<unsigned long long>(lost));
        std::printf("  recorder: %.0f messages/s, %.2f MB/s to disk (%s)\n", static_cast<double>(written) / elapsed,
                    file_mb / elapsed, compression->c_str());
        std::printf("  plain sequential write, same directory: %.1f MB/s\n", plain);
      }
    } catch (const std::exception& e) {
      std::remove(bag.c_str());
      std::cerr << "alma bench bag: " << e.what() << "\n";
      throw alma::cli::ExitCode(1);
    }
  });
}

}  // namespace

ALMA_CLI_COMMAND("bench", AddBenchBag);
