// `alma bench rt`: cycle time and wake-up jitter of a periodic loop (absolute CLOCK_MONOTONIC deadlines, as the
// executor), with normal scheduling and with SCHED_FIFO (+ optional mlockall and CPU affinity). docs/deploy.md.
#include "alma/cli/registry.hpp"

#include <nlohmann/json.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

namespace {

uint64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<uint64_t>(ts.tv_nsec);
}

void SleepUntil(uint64_t t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / 1'000'000'000ull);
  ts.tv_nsec = static_cast<long>(t % 1'000'000'000ull);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

struct Quantiles {
  double median = 0, p99 = 0, max = 0;
};

Quantiles Summarize(std::vector<double> v) {
  Quantiles q;
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  q.median = v[v.size() / 2];
  q.p99 = v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  q.max = v.back();
  return q;
}

struct RunResult {
  bool fifo_requested = false;
  bool fifo_applied = false;
  bool affinity_applied = false;
  std::string note;
  Quantiles late_us, cycle_us;
  uint64_t overruns = 0;
};

// One run in its own thread: `cycles` periods of `period_ns`, each doing `work_us` of busy work.
RunResult Run(uint64_t period_ns, int cycles, double work_us, int priority, int cpu) {
  RunResult r;
  r.fifo_requested = priority > 0;
  std::thread t([&] {
    if (priority > 0) {
      sched_param sp{};
      sp.sched_priority = priority;
      const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      r.fifo_applied = err == 0;
      if (err != 0) r.note = std::string("SCHED_FIFO not permitted: ") + std::strerror(err);
    }
    if (cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      r.affinity_applied = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
    }
    std::vector<double> late(static_cast<size_t>(cycles)), cycle(static_cast<size_t>(cycles));
    uint64_t next = NowNs() + period_ns;
    uint64_t last_woke = 0;
    for (int k = 0; k < cycles; ++k) {
      SleepUntil(next);
      const uint64_t woke = NowNs();
      late[static_cast<size_t>(k)] = static_cast<double>(woke - std::min(woke, next)) * 1e-3;
      cycle[static_cast<size_t>(k)] = last_woke == 0 ? static_cast<double>(period_ns) * 1e-3
                                                      : static_cast<double>(woke - last_woke) * 1e-3;
      last_woke = woke;
      const uint64_t work_end = woke + static_cast<uint64_t>(work_us * 1e3);
      while (NowNs() < work_end) {
      }
      next += period_ns;
      if (NowNs() > next) {  // overrun: skip ahead like the executor
        ++r.overruns;
        next = NowNs() + period_ns;
      }
    }
    r.late_us = Summarize(late);
    r.cycle_us = Summarize(cycle);
  });
  t.join();
  return r;
}

nlohmann::ordered_json Json(const Quantiles& q) { return {{"median", q.median}, {"p99", q.p99}, {"max", q.max}}; }

nlohmann::ordered_json Json(const RunResult& r) {
  nlohmann::ordered_json j = {{"sched_fifo", r.fifo_applied},
                              {"wakeup_late_us", Json(r.late_us)},
                              {"cycle_us", Json(r.cycle_us)},
                              {"overruns", r.overruns}};
  if (!r.note.empty()) j["note"] = r.note;
  return j;
}

void AddBenchRt(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("rt", "Periodic-loop cycle time and wake-up jitter, normal vs SCHED_FIFO");
  struct Args {
    bool json = false;
    double rate_hz = 1000.0;
    double duration_s = 5.0;
    double work_us = 50.0;
    int priority = 80;
    int cpu = -1;
    bool lock_memory = true;
  };
  auto a = std::make_shared<Args>();
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->add_option("--rate", a->rate_hz, "Loop rate (Hz)")->capture_default_str()->check(CLI::Range(1.0, 20000.0));
  cmd->add_option("--duration", a->duration_s, "Seconds per run")->capture_default_str()->check(CLI::Range(0.1, 600.0));
  cmd->add_option("--work-us", a->work_us, "Busy work per cycle (us)")->capture_default_str()->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--priority", a->priority, "SCHED_FIFO priority of the real-time run")
      ->capture_default_str()->check(CLI::Range(1, 99));
  cmd->add_option("--cpu", a->cpu, "Pin the real-time run to this CPU (-1: no affinity)")->capture_default_str();
  cmd->add_option("--lock-memory", a->lock_memory, "mlockall before the real-time run")->capture_default_str();
  cmd->callback([a] {
    const uint64_t period_ns = static_cast<uint64_t>(1e9 / a->rate_hz);
    const int cycles = std::max(10, static_cast<int>(a->duration_s * a->rate_hz));
    const RunResult normal = Run(period_ns, cycles, a->work_us, 0, -1);
    std::string lock_note;
    bool locked = false;
    if (a->lock_memory) {
      locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
      if (!locked) lock_note = std::string("mlockall failed: ") + std::strerror(errno);
    }
    const RunResult fifo = Run(period_ns, cycles, a->work_us, a->priority, a->cpu);
    if (locked) munlockall();
    if (!fifo.fifo_applied) std::cerr << "alma bench rt: warning: " << fifo.note << " (run as root or with CAP_SYS_NICE)\n";
    if (!lock_note.empty()) std::cerr << "alma bench rt: warning: " << lock_note << "\n";
    if (a->json) {
      nlohmann::ordered_json out = {{"rate_hz", a->rate_hz},
                                    {"cycles", cycles},
                                    {"work_us", a->work_us},
                                    {"normal", Json(normal)},
                                    {"realtime", Json(fifo)}};
      out["realtime"]["priority"] = a->priority;
      out["realtime"]["cpu"] = a->cpu;
      out["realtime"]["memory_locked"] = locked;
      std::cout << out.dump() << std::endl;
    } else {
      std::printf("%d cycles at %.0f Hz, %.0f us work per cycle\n", cycles, a->rate_hz, a->work_us);
      for (const auto* r : {&normal, &fifo}) {
        std::printf("  %-22s wake-up late median %7.1f p99 %7.1f max %8.1f us; cycle median %7.1f p99 %7.1f max %8.1f us; overruns %llu\n",
                    r == &normal ? "normal scheduling" : (fifo.fifo_applied ? "SCHED_FIFO" : "SCHED_FIFO (refused)"),
                    r->late_us.median, r->late_us.p99, r->late_us.max, r->cycle_us.median, r->cycle_us.p99,
                    r->cycle_us.max, static_cast<unsigned long long>(r->overruns));
      }
    }
  });
}

}  // namespace

ALMA_CLI_COMMAND("bench", AddBenchRt);
