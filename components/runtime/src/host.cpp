// Executor: one thread per component, absolute-deadline periodic steps, ComponentStatus reporting.
#include "alma/runtime/host.hpp"

#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>

namespace alma::runtime {

namespace {
constexpr size_t kWindowCapacity = 4096;
constexpr uint64_t kPollNs = 50'000'000;  // stop-flag poll interval while idle

void SleepUntil(uint64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000ull);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000ull);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

alma::msg::LifecycleState ToMsg(LifecycleState s) {
  switch (s) {
    case LifecycleState::kUnconfigured: return alma::msg::LIFECYCLE_UNCONFIGURED;
    case LifecycleState::kInactive: return alma::msg::LIFECYCLE_INACTIVE;
    case LifecycleState::kActive: return alma::msg::LIFECYCLE_ACTIVE;
    case LifecycleState::kFinalized: return alma::msg::LIFECYCLE_FINALIZED;
    case LifecycleState::kErrorProcessing: return alma::msg::LIFECYCLE_ERROR_PROCESSING;
  }
  return alma::msg::LIFECYCLE_UNCONFIGURED;
}
}  // namespace

struct ComponentHost::StatusWriter {
  explicit StatusWriter(Participant& participant)
      : publisher(participant, kComponentStatusTopic, QosProfile::kStatus) {}
  Publisher<alma::msg::ComponentStatus> publisher;
};

struct ComponentHost::Entry {
  std::unique_ptr<Component> component;
  YAML::Node params;
  std::string source;
  std::string key_prefix;
  std::thread thread;
  std::atomic<bool> done{false};
  std::atomic<bool> failed{false};
  // clock: sim. The sim-clock thread steps the component while `ready` (Active); step_mutex orders its steps
  // against the component thread's status reports and shutdown.
  bool sim_clock = false;
  bool grouped = false;  // RealtimeOptions::one_thread: stepped by RunGroup(), which also reports its status
  std::atomic<bool> ready{false};
  std::mutex step_mutex;
  uint64_t next_due_ns = 0;
  uint64_t period_ns = 0;
  StepContext step;
  // Loop statistics over the current status window (preallocated: no allocation in the loop).
  std::vector<double> window = std::vector<double>(kWindowCapacity);
  std::vector<double> scratch = std::vector<double>(kWindowCapacity);
  size_t window_count = 0;
  double window_max_us = 0.0;
  double window_late_max_us = 0.0;
  uint64_t cycles = 0;
  uint64_t overruns = 0;
  uint64_t status_seq = 0;
  alma::msg::ComponentStatus status{};
};

ComponentHost::ComponentHost(Participant& participant, const ComponentRegistry& registry)
    : ComponentHost(participant, registry, Options{}) {}

ComponentHost::ComponentHost(Participant& participant, const ComponentRegistry& registry, Options options)
    : participant_(participant), registry_(registry), options_(options),
      status_(std::make_unique<StatusWriter>(participant)) {}

// The simulation clock of `clock: sim` components: the newest SimClock tick, and the lockstep answer.
struct ComponentHost::SimClockDriver {
  SimClockDriver(Participant& participant, const Options& options)
      : ack(participant, options.lockstep_ack_topic, QosProfile::kState),
        clock(participant, options.sim_clock_topic, QosProfile::kStatus, [this](const alma::msg::SimClock& m) {
          {
            std::lock_guard<std::mutex> lock(mutex);
            latest = m;
            ++ticks;
          }
          ticked.notify_one();
        }) {}
  std::mutex mutex;
  std::condition_variable ticked;
  alma::msg::SimClock latest{};
  uint64_t ticks = 0;
  std::atomic<uint64_t> answers{0};
  std::thread thread;
  Publisher<alma::msg::SimClock> ack;
  alma::msg::SimClock answer{};
  Subscription<alma::msg::SimClock> clock;  // last: destroyed first, so no tick arrives in a half-destroyed driver
};

ComponentHost::~ComponentHost() {
  RequestStop();
  Join();
  sim_clock_.reset();
  entries_.clear();  // components (and their DDS entities) before the status writer
}

Component& ComponentHost::Add(const ComponentSpec& spec) {
  ComponentContext context{spec.name, spec.type, &participant_};
  auto component = registry_.Create(spec.type, context);
  Component& added =
      Add(std::move(component), spec.params, spec.source.empty() ? "<inline>" : spec.source, spec.clock);
  entries_.back()->key_prefix = spec.key_prefix;  // parameter errors name the key path inside the launch file
  return added;
}

Component& ComponentHost::Add(std::unique_ptr<Component> component, YAML::Node params, std::string source,
                              std::string clock) {
  if (started_) throw std::logic_error("ComponentHost::Add after Start");
  if (!clock.empty() && clock != "steady" && clock != "sim") {
    throw std::invalid_argument("component '" + component->Name() + "': unknown clock '" + clock +
                                "' (expected steady or sim)");
  }
  if (Find(component->Name()) != nullptr) {
    throw std::invalid_argument("duplicate component name '" + component->Name() + "' in one process");
  }
  auto entry = std::make_unique<Entry>();
  entry->component = std::move(component);
  entry->params = params;
  entry->source = std::move(source);
  entry->sim_clock = clock == "sim";
  entries_.push_back(std::move(entry));
  return *entries_.back()->component;
}

void ComponentHost::Start() {
  if (started_) return;
  started_ = true;
  const bool any_sim_clock =
      std::any_of(entries_.begin(), entries_.end(), [](const auto& e) { return e->sim_clock; });
  if (any_sim_clock) {
    sim_clock_ = std::make_unique<SimClockDriver>(participant_, options_);
    sim_clock_->thread = std::thread([this] { RunSimClock(); });
  }
  if (options_.realtime && options_.rt.priority == 0) options_.rt.priority = 50;  // `realtime: true`
  if (options_.rt.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::fprintf(stderr, "[host] warning: mlockall failed (%s): memory not locked\n", std::strerror(errno));
  }
  if (options_.rt.one_thread) {
    for (auto& entry : entries_) entry->grouped = !entry->sim_clock;
    if (std::any_of(entries_.begin(), entries_.end(), [](const auto& e) { return e->grouped; })) {
      group_running_.store(true);
      group_thread_ = std::thread([this] { RunGroup(); });
    }
  }
  for (auto& entry : entries_) {
    Entry* e = entry.get();
    e->thread = std::thread([this, e] { RunComponent(*e); });
  }
}

void ComponentHost::RequestStop() {
  stop_.store(true, std::memory_order_release);
  barrier_cv_.notify_all();
}

void ComponentHost::Join() {
  for (auto& entry : entries_) {
    if (entry->thread.joinable()) entry->thread.join();
  }
  if (group_thread_.joinable()) group_thread_.join();
  if (sim_clock_ && sim_clock_->thread.joinable()) {
    stop_.store(true, std::memory_order_release);  // every component has ended: the clock thread ends too
    sim_clock_->ticked.notify_all();
    sim_clock_->thread.join();
  }
}

bool ComponentHost::AllStopped() const {
  for (const auto& entry : entries_) {
    if (!entry->done.load()) return false;
  }
  return true;
}

bool ComponentHost::AnyFailed() const {
  for (const auto& entry : entries_) {
    if (entry->failed.load()) return true;
  }
  return false;
}

Component* ComponentHost::Find(const std::string& name) {
  for (auto& entry : entries_) {
    if (entry->component->Name() == name) return entry->component.get();
  }
  return nullptr;
}

size_t ComponentHost::Size() const { return entries_.size(); }

uint64_t ComponentHost::SimClockTicksReceived() const {
  if (!sim_clock_) return 0;
  std::lock_guard<std::mutex> lock(sim_clock_->mutex);
  return sim_clock_->ticks;
}

uint64_t ComponentHost::SimClockAnswersSent() const {
  return sim_clock_ ? sim_clock_->answers.load(std::memory_order_relaxed) : 0;
}

namespace {
// One step's loop statistics (the ComponentStatus window).
// `started`: when this component's Step() began (later than `woke` when one thread steps several components).
template <class E>
void RecordStep(E& e, uint64_t scheduled, uint64_t woke, uint64_t started, uint64_t finished) {
  ++e.cycles;
  const double duration_us = static_cast<double>(finished - started) * 1e-3;
  e.window[e.window_count % kWindowCapacity] = duration_us;
  ++e.window_count;
  e.window_max_us = std::max(e.window_max_us, duration_us);
  e.window_late_max_us = std::max(e.window_late_max_us, static_cast<double>(woke - std::min(woke, scheduled)) * 1e-3);
}
}  // namespace

namespace {
/// Bound of the wait for a lockstep step's asynchronous samples to be acknowledged (in-process: microseconds).
constexpr double kLockstepDeliveryTimeoutS = 0.05;
}  // namespace

void ComponentHost::RunSimClock() {
  SimClockDriver& d = *sim_clock_;
  uint64_t seen = 0;
  while (!stop_.load(std::memory_order_acquire)) {
    alma::msg::SimClock tick;
    {
      std::unique_lock<std::mutex> lock(d.mutex);
      d.ticked.wait_for(lock, std::chrono::milliseconds(50),
                        [&] { return stop_.load(std::memory_order_acquire) || d.ticks != seen; });
      if (stop_.load(std::memory_order_acquire) || d.ticks == seen) continue;
      seen = d.ticks;
      tick = d.latest;
    }
    // Answer only once every sim-clocked component is Active (or has ended): a lockstep simulation waits for them.
    bool all_ready = true;
    for (const auto& entry : entries_) {
      if (entry->sim_clock && !entry->ready.load() && !entry->done.load() && !entry->failed.load()) all_ready = false;
    }
    if (!all_ready) continue;
    const uint64_t now = tick.sim_time_ns();
    const uint64_t half_step = static_cast<uint64_t>(0.5e9 * std::max(0.0, tick.step_size()));
    for (auto& entry : entries_) {
      Entry& e = *entry;
      if (!e.sim_clock || e.period_ns == 0) continue;
      std::lock_guard<std::mutex> lock(e.step_mutex);
      if (!e.ready.load()) continue;
      if (e.next_due_ns != 0 && now + half_step < e.next_due_ns) continue;  // not due at this tick
      if (e.next_due_ns == 0 || now >= e.next_due_ns + e.period_ns) e.next_due_ns = now;  // first, or ticks skipped
      e.step.now_ns = now;
      const uint64_t woke = SteadyNowNs();
      const StepStatus status = e.component->StepOnce(e.step);
      // Lockstep: what this step published asynchronously (the plan) reaches the next component of this tick.
      if (!options_.lockstep_names.empty()) participant_.WaitForAsyncDeliveries(kLockstepDeliveryTimeoutS);
      RecordStep(e, woke, woke, woke, SteadyNowNs());
      ++e.step.cycle;
      e.next_due_ns += e.period_ns;
      if (!status.ok()) {
        std::fprintf(stderr, "[%s] step failed: %s\n", e.component->Name().c_str(), e.component->LastError().c_str());
        e.failed.store(true);
        e.ready.store(false);
      }
    }
    for (const auto& name : options_.lockstep_names) {
      FillHeader(d.answer.header(), now, tick.step(), name.c_str());
      d.answer.sim_time_ns(now);
      d.answer.step(tick.step());
      d.answer.step_size(tick.step_size());
      d.ack.Publish(d.answer);
    }
    d.answers.fetch_add(1, std::memory_order_relaxed);
  }
}

namespace {
// Fills and publishes one component's ComponentStatus from its loop window, then starts a new window.
template <class E, class Pub>
void PublishStatus(E& e, Pub& publisher) {
  Component& c = *e.component;
  auto& s = e.status;
  FillHeader(s.header(), WallNowNs(), e.status_seq++, "");
  s.state(ToMsg(c.State()));
  s.rate_hz(c.RateHz());
  s.cycles(e.cycles);
  s.overruns(e.overruns);
  double median = 0.0;
  const size_t n = std::min(e.window_count, kWindowCapacity);
  if (n > 0) {
    std::copy(e.window.begin(), e.window.begin() + static_cast<long>(n), e.scratch.begin());
    std::nth_element(e.scratch.begin(), e.scratch.begin() + static_cast<long>(n / 2),
                     e.scratch.begin() + static_cast<long>(n));
    median = e.scratch[n / 2];
  }
  s.loop_median_us(median);
  s.loop_max_us(e.window_max_us);
  s.wakeup_late_max_us(e.window_late_max_us);
  if (c.LastErrorCode() != s.error_code()) {  // the text is copied only when the error changes
    s.error_code(c.LastErrorCode());
    s.last_error(c.LastError().substr(0, 255));
  }
  publisher.Publish(s);
  e.window_count = 0;
  e.window_max_us = 0.0;
  e.window_late_max_us = 0.0;
}
}  // namespace

void ComponentHost::ApplyRealtime(const std::string& who) const {
  const RealtimeOptions& rt = options_.rt;
  if (rt.priority > 0) {
    sched_param param{};
    param.sched_priority = std::clamp(rt.priority, 1, 99);
    if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); err != 0) {
      std::fprintf(stderr, "[%s] warning: SCHED_FIFO priority %d not permitted (%s; needs root, CAP_SYS_NICE or an "
                   "rtprio limit): running with normal priority\n", who.c_str(), param.sched_priority,
                   std::strerror(err));
    }
  }
  if (rt.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(rt.cpu, &set);
    if (const int err = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); err != 0) {
      std::fprintf(stderr, "[%s] warning: cannot pin to CPU %d (%s)\n", who.c_str(), rt.cpu, std::strerror(err));
    }
  }
}

void ComponentHost::RunGroup() {
  ApplyRealtime("rt_group");
  const uint64_t status_period_ns = static_cast<uint64_t>(options_.status_period_s * 1e9);
  // Wait until every grouped component is Active (ready) or has ended.
  auto settled = [&] {
    for (const auto& entry : entries_) {
      if (entry->grouped && !entry->ready.load() && !entry->done.load() && !entry->failed.load()) return false;
    }
    return true;
  };
  while (!stop_.load(std::memory_order_acquire) && !settled()) SleepUntil(SteadyNowNs() + 1'000'000);
  uint64_t tick_ns = 0;  // the fastest grouped component's period
  for (const auto& entry : entries_) {
    if (entry->grouped && entry->ready.load() && entry->period_ns > 0) {
      tick_ns = tick_ns == 0 ? entry->period_ns : std::min(tick_ns, entry->period_ns);
    }
  }
  if (tick_ns == 0) tick_ns = kPollNs;
  uint64_t next = SteadyNowNs();
  uint64_t next_status = next + status_period_ns;
  for (auto& entry : entries_) entry->next_due_ns = next + tick_ns;
  while (!stop_.load(std::memory_order_acquire)) {
    next += tick_ns;
    SleepUntil(next);
    if (stop_.load(std::memory_order_acquire)) break;
    const uint64_t woke = SteadyNowNs();
    for (auto& entry : entries_) {  // launch order
      Entry& e = *entry;
      if (!e.grouped || !e.ready.load(std::memory_order_acquire) || e.period_ns == 0) continue;
      if (next + tick_ns / 2 < e.next_due_ns) continue;  // not due at this tick
      e.step.now_ns = next;
      const uint64_t started = SteadyNowNs();
      const StepStatus status = e.component->StepOnce(e.step);
      const uint64_t finished = SteadyNowNs();
      ++e.step.cycle;
      RecordStep(e, next, woke, started, finished);
      e.next_due_ns += e.period_ns;
      if (finished > next + e.period_ns) {  // this component's cycle ended after its next deadline
        ++e.overruns;
        e.next_due_ns = finished + e.period_ns;
      }
      if (!status.ok()) {
        std::fprintf(stderr, "[%s] step failed: %s\n", e.component->Name().c_str(), e.component->LastError().c_str());
        e.ready.store(false);
        e.failed.store(true);  // last touch: the component thread shuts it down
      }
    }
    const uint64_t now = SteadyNowNs();
    if (now > next + tick_ns) next = now;  // the tick overran: skip ahead instead of bursting
    if (now >= next_status) {
      for (auto& entry : entries_) {
        if (entry->grouped && entry->ready.load()) PublishStatus(*entry, status_->publisher);
      }
      next_status = now + status_period_ns;
    }
  }
  group_running_.store(false, std::memory_order_release);
}

void ComponentHost::RunComponent(Entry& e) {
  Component& c = *e.component;
  auto publish_status = [&](uint64_t) { PublishStatus(e, status_->publisher); };
  e.status.name(c.Name().substr(0, 64));
  e.status.type(c.Type().substr(0, 64));
  e.status.pid(static_cast<uint32_t>(getpid()));
  auto fail = [&](const char* what) {
    std::fprintf(stderr, "[%s] %s: %s\n", c.Name().c_str(), what, c.LastError().c_str());
    e.failed.store(true);
  };

  if (!e.grouped) ApplyRealtime(c.Name());  // grouped: the group thread is the real-time one

  const uint64_t status_period_ns = static_cast<uint64_t>(options_.status_period_s * 1e9);
  publish_status(SteadyNowNs());
  bool ok = c.Configure(e.params, e.source, e.key_prefix);
  if (!ok) fail("configure failed");
  {
    // Activate only when every component of the process has configured (all its readers and writers exist), so
    // that no component starts publishing while another one is still creating its DDS entities.
    std::unique_lock<std::mutex> lock(barrier_mutex_);
    ++configured_;
    barrier_cv_.notify_all();
    barrier_cv_.wait(lock, [&] { return configured_ >= entries_.size() || stop_.load(std::memory_order_acquire); });
  }
  if (ok) {
    publish_status(SteadyNowNs());
    ok = c.Activate();
    if (!ok) fail("activate failed");
  }
  if (ok && e.sim_clock) {  // stepped by RunSimClock(); this thread reports status and shuts down
    {
      std::lock_guard<std::mutex> lock(e.step_mutex);
      publish_status(SteadyNowNs());
      const double rate = c.RateHz();
      e.period_ns = rate > 0.0 ? static_cast<uint64_t>(1e9 / rate + 0.5) : 0;
      e.step.period_s = rate > 0.0 ? 1.0 / rate : 0.0;
      e.next_due_ns = 0;
      e.ready.store(true);
    }
    uint64_t next_status = SteadyNowNs() + status_period_ns;
    while (!stop_.load(std::memory_order_acquire) && !e.failed.load()) {
      SleepUntil(SteadyNowNs() + std::min<uint64_t>(kPollNs, status_period_ns));
      if (SteadyNowNs() < next_status) continue;
      std::lock_guard<std::mutex> lock(e.step_mutex);
      publish_status(SteadyNowNs());
      next_status = SteadyNowNs() + status_period_ns;
    }
    std::lock_guard<std::mutex> lock(e.step_mutex);
    e.ready.store(false);
    ok = false;  // skip the own-thread loop below
  }
  if (ok && e.grouped) {  // stepped and reported by RunGroup(); this thread waits, then shuts down
    publish_status(SteadyNowNs());
    const double rate = c.RateHz();
    e.period_ns = rate > 0.0 ? static_cast<uint64_t>(1e9 / rate + 0.5) : 0;
    e.step.period_s = rate > 0.0 ? 1.0 / rate : 0.0;
    e.next_due_ns = 0;
    e.ready.store(true);
    while (!stop_.load(std::memory_order_acquire) && !e.failed.load()) SleepUntil(SteadyNowNs() + kPollNs);
    // On stop the group thread may still be stepping this component: wait until it has ended. A failed step was
    // the group thread's last touch of this entry.
    if (!e.failed.load()) {
      while (group_running_.load(std::memory_order_acquire)) SleepUntil(SteadyNowNs() + 1'000'000);
    }
    e.ready.store(false);
    ok = false;
  }
  if (ok) {
    publish_status(SteadyNowNs());
    const double rate = c.RateHz();
    const uint64_t period_ns = rate > 0.0 ? static_cast<uint64_t>(1e9 / rate) : 0;
    uint64_t next = SteadyNowNs();
    uint64_t next_status = next + status_period_ns;
    StepContext step;
    step.period_s = rate > 0.0 ? 1.0 / rate : 0.0;
    while (!stop_.load(std::memory_order_acquire)) {
      if (period_ns == 0) {
        SleepUntil(SteadyNowNs() + kPollNs);
      } else {
        next += period_ns;
        // Long periods: sleep in slices so that a stop request is seen quickly.
        for (uint64_t now = SteadyNowNs(); next > now + kPollNs && !stop_.load(); now = SteadyNowNs()) {
          SleepUntil(now + kPollNs);
        }
        if (stop_.load(std::memory_order_acquire)) break;
        SleepUntil(next);
        const uint64_t woke = SteadyNowNs();
        step.now_ns = next;
        const StepStatus status = c.StepOnce(step);
        const uint64_t finished = SteadyNowNs();
        ++step.cycle;
        RecordStep(e, next, woke, woke, finished);
        if (finished > next + period_ns) {
          ++e.overruns;
          next = finished;  // skip the missed periods instead of bursting to catch up
        }
        if (!status.ok()) {
          fail("step failed");
          break;
        }
      }
      const uint64_t now = SteadyNowNs();
      if (now >= next_status) {
        publish_status(now);
        next_status = now + status_period_ns;
      }
    }
  }
  {
    std::lock_guard<std::mutex> lock(shutdown_mutex_);  // one component's endpoints at a time (host.hpp)
    c.Shutdown();
  }
  publish_status(SteadyNowNs());
  e.done.store(true);
}

void BlockTerminationSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int WaitForTerminationSignal(int timeout_ms) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  timespec ts{};
  ts.tv_sec = timeout_ms / 1000;
  ts.tv_nsec = static_cast<long>(timeout_ms % 1000) * 1'000'000L;
  const int sig = sigtimedwait(&set, nullptr, &ts);
  return sig > 0 ? sig : 0;
}

}  // namespace alma::runtime
