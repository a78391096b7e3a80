// `alma bench dds`: round-trip latency of JointState through the runtime wrappers vs plain Fast DDS.
#include "alma/cli/registry.hpp"
#include "alma/runtime/bench.hpp"
#include "alma/runtime/participant.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace {

std::string SelfExecutable() {
  char buffer[4096];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof(buffer) - 1);
  if (n <= 0) return "alma";
  buffer[n] = '\0';
  return buffer;
}

void AddBenchDds(CLI::App& bench) {
  auto* cmd = bench.add_subcommand(
      "dds", "JointState round trip between two processes: runtime Publisher/Subscription vs plain Fast DDS "
             "(same QoS and transport, interleaved blocks)");
  auto json = std::make_shared<bool>(false);
  auto samples = std::make_shared<int>(4000);
  auto warmup = std::make_shared<int>(300);
  auto block = std::make_shared<int>(50);
  auto pong = std::make_shared<bool>(false);
  auto domain = std::make_shared<int>(-1);
  auto lifetime = std::make_shared<double>(600.0);
  cmd->add_flag("--json", *json, "Print one JSON object: runtime_us, raw_us (median, p99), ratio_median");
  cmd->add_option("--samples", *samples, "Round trips per path")->capture_default_str()->check(CLI::Range(10, 1000000));
  cmd->add_option("--warmup", *warmup, "Discarded round trips per path")->capture_default_str()->check(CLI::Range(0, 100000));
  cmd->add_option("--block", *block, "Round trips per path before switching paths")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--domain", *domain, "DDS domain (default: ALMA_DOMAIN_ID, else one derived from the pid)");
  cmd->add_flag("--pong", *pong, "Internal: run the echo side")->group("");
  cmd->add_option("--lifetime", *lifetime, "Internal: echo side lifetime (s)")->group("");
  cmd->callback([=] {
    int d = *domain;
    if (d < 0) {
      const int env = alma::runtime::DefaultTransportConfig().domain_id;
      d = getenv("ALMA_DOMAIN_ID") != nullptr ? env : 150 + static_cast<int>(getpid() % 80);
    }
    if (*pong) {
      const int rc = alma::runtime::RunDdsBenchPong(d, *lifetime);
      if (rc != 0) throw alma::cli::ExitCode(rc);
      return;
    }
    alma::runtime::DdsBenchOptions options;
    options.executable = SelfExecutable();
    options.domain_id = d;
    options.samples = *samples;
    options.warmup = *warmup;
    options.block = *block;
    alma::runtime::DdsBenchResult r;
    try {
      r = alma::runtime::RunDdsBench(options);
    } catch (const std::exception& e) {
      std::cerr << "alma bench dds: " << e.what() << "\n";
      throw alma::cli::ExitCode(1);
    }
    if (*json) {
      nlohmann::ordered_json out = {{"runtime_us", {{"median", r.runtime.median_us}, {"p99", r.runtime.p99_us}}},
                            {"raw_us", {{"median", r.raw.median_us}, {"p99", r.raw.p99_us}}},
                            {"ratio_median", r.ratio_median}};
      std::cout << out.dump() << std::endl;
    } else {
      std::printf("JointState round trip, %zu samples per path (lost: runtime %zu, raw %zu)\n", r.runtime.count,
                  r.runtime.lost, r.raw.lost);
      std::printf("  runtime wrappers: median %8.1f us  p99 %8.1f us  mean %8.1f us  max %8.1f us\n",
                  r.runtime.median_us, r.runtime.p99_us, r.runtime.mean_us, r.runtime.max_us);
      std::printf("  plain Fast DDS:   median %8.1f us  p99 %8.1f us  mean %8.1f us  max %8.1f us\n", r.raw.median_us,
                  r.raw.p99_us, r.raw.mean_us, r.raw.max_us);
      std::printf("  ratio of medians (runtime / raw): %.3f\n", r.ratio_median);
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchDds);

}  // namespace
