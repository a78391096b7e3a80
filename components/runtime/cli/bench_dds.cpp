// `alma bench dds`: round-trip latency of JointState through the runtime wrappers vs plain Fast DDS.
#include "alma/cli/registry.hpp"
#include "alma/runtime/bench.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/security.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace {

std::string SelfExecutable() {
  char buffer[4096];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof(buffer) - 1);
  if (n <= 0) return "alma";
  buffer[n] = '\0';
  return buffer;
}

nlohmann::ordered_json StatsJson(const alma::runtime::LatencyStats& s) {
  return {{"median", s.median_us}, {"p99", s.p99_us}, {"mean", s.mean_us}, {"max", s.max_us}, {"lost", s.lost}};
}

// `--secure`: the same benchmark without and with DDS Security (both sides of the secured run use one throw-away
// identity `bench`, which may use the benchmark topics); added = secure - plain on the runtime path.
void RunSecureComparison(const alma::runtime::DdsBenchOptions& options, bool json) {
  namespace fs = std::filesystem;
  char tmpl[] = "/tmp/alma_bench_security_XXXXXX";
  if (mkdtemp(tmpl) == nullptr) {
    std::cerr << "alma bench dds: cannot create a temporary directory\n";
    throw alma::cli::ExitCode(1);
  }
  const std::string dir = tmpl;
  alma::runtime::DdsBenchResult plain, secured;
  int rc = 0;
  try {
    alma::runtime::SecurityInitOptions init;
    init.out_dir = dir;
    init.identities = {{"bench", {}, {}}};
    alma::runtime::GenerateSecurityDir(init);
    unsetenv("ALMA_SECURITY_DIR");
    unsetenv("ALMA_SECURITY_IDENTITY");
    plain = alma::runtime::RunDdsBench(options);
    setenv("ALMA_SECURITY_DIR", dir.c_str(), 1);  // read by both sides (the echo child inherits it)
    setenv("ALMA_SECURITY_IDENTITY", "bench", 1);
    secured = alma::runtime::RunDdsBench(options);
    unsetenv("ALMA_SECURITY_DIR");
    unsetenv("ALMA_SECURITY_IDENTITY");
  } catch (const std::exception& e) {
    std::cerr << "alma bench dds --secure: " << e.what() << "\n";
    rc = 1;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (rc != 0) throw alma::cli::ExitCode(rc);
  const double added_median = secured.runtime.median_us - plain.runtime.median_us;
  const double added_p99 = secured.runtime.p99_us - plain.runtime.p99_us;
  if (json) {
    nlohmann::ordered_json out = {
        {"plain", {{"runtime_us", StatsJson(plain.runtime)}, {"raw_us", StatsJson(plain.raw)}}},
        {"secure", {{"runtime_us", StatsJson(secured.runtime)}, {"raw_us", StatsJson(secured.raw)}}},
        {"added_round_trip_us", {{"median", added_median}, {"p99", added_p99}}},
        {"secure_over_plain_median", plain.runtime.median_us > 0 ? secured.runtime.median_us / plain.runtime.median_us : 0.0},
        {"security", "PKI-DH + Access-Permissions + AES-GCM-GMAC (data, metadata, discovery, liveliness encrypted)"}};
    std::cout << out.dump() << std::endl;
  } else {
    std::printf("JointState round trip, runtime wrappers, %zu samples\n", plain.runtime.count);
    std::printf("  plain:   median %8.1f us  p99 %8.1f us\n", plain.runtime.median_us, plain.runtime.p99_us);
    std::printf("  secure:  median %8.1f us  p99 %8.1f us\n", secured.runtime.median_us, secured.runtime.p99_us);
    std::printf("  added by DDS Security: median %+.1f us, p99 %+.1f us\n", added_median, added_p99);
  }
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
  auto secure = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print one JSON object: runtime_us, raw_us (median, p99), ratio_median");
  cmd->add_option("--samples", *samples, "Round trips per path")->capture_default_str()->check(CLI::Range(10, 1000000));
  cmd->add_option("--warmup", *warmup, "Discarded round trips per path")->capture_default_str()->check(CLI::Range(0, 100000));
  cmd->add_option("--block", *block, "Round trips per path before switching paths")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--domain", *domain, "DDS domain (default: ALMA_DOMAIN_ID, else one derived from the pid)");
  cmd->add_flag("--secure", *secure,
                "Run twice, plain then with DDS Security (PKI-DH, Access-Permissions, AES-GCM-GMAC; a throw-away "
                "security directory), and report the added round trip (JSON: plain, secure, added_round_trip_us)");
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
    if (*secure) {
      RunSecureComparison(options, *json);
      return;
    }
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
