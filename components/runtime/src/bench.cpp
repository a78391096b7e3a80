// DDS round-trip benchmark: runtime wrappers vs plain Fast DDS, same QoS and transport, interleaved.
#include "alma/runtime/bench.hpp"

#include "alma/runtime/graph.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "participant_impl.hpp"

#include "alma/msg/JointStatePubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace alma::runtime {

namespace {
const QosProfile kBenchQos = QosProfile::kSensor;  // the JointState profile
const char* kPingRuntime = "/alma/bench/ping_runtime";
const char* kPongRuntime = "/alma/bench/pong_runtime";
const char* kPingRaw = "/alma/bench/ping_raw";
const char* kPongRaw = "/alma/bench/pong_raw";

// Plain Fast DDS endpoint pair: a writer on `out` and a reader on `in` whose listener calls `on_sample`.
class RawEndpoints : public dds::DataReaderListener {
 public:
  RawEndpoints(const std::string& name, int domain, const char* in, const char* out,
               std::function<void(alma::msg::JointState&)> on_sample)
      : on_sample_(std::move(on_sample)) {
    TransportConfig config = DefaultTransportConfig();
    config.domain_id = domain;
    auto* factory = dds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(domain, MakeParticipantQos(name, config));
    if (participant_ == nullptr) throw std::runtime_error("raw DDS participant creation failed");
    dds::TypeSupport type(new alma::msg::JointStatePubSubType());
    type.register_type(participant_);
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    topic_in_ = participant_->create_topic(in, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    topic_out_ = participant_->create_topic(out, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    writer_ = publisher_->create_datawriter(topic_out_, MakeWriterQos(kBenchQos));
    reader_ = subscriber_->create_datareader(topic_in_, MakeReaderQos(kBenchQos), this, dds::StatusMask::data_available());
    if (writer_ == nullptr || reader_ == nullptr) throw std::runtime_error("raw DDS endpoint creation failed");
  }
  ~RawEndpoints() override {
    reader_->set_listener(nullptr);
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) on_sample_(sample_);
    }
  }
  bool Write(alma::msg::JointState& message) { return writer_->write(&message); }
  size_t Matched() const {
    dds::PublicationMatchedStatus w;
    dds::SubscriptionMatchedStatus r;
    writer_->get_publication_matched_status(w);
    reader_->get_subscription_matched_status(r);
    return static_cast<size_t>(std::max(0, std::min(w.current_count, r.current_count)));
  }

 private:
  std::function<void(alma::msg::JointState&)> on_sample_;
  alma::msg::JointState sample_{};
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  dds::Topic* topic_in_ = nullptr;
  dds::Topic* topic_out_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

// The same wait for both paths: the reply callback stores the sequence number and wakes the pinger.
class ReplyWaiter {
 public:
  void Arrived(uint64_t seq) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_ = seq;
    }
    cv_.notify_one();
  }
  bool WaitFor(uint64_t seq, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return last_ == seq; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  uint64_t last_ = UINT64_MAX;
};

uint64_t NowNs() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}
}  // namespace

LatencyStats Summarize(std::vector<double> samples, size_t lost) {
  LatencyStats s;
  s.count = samples.size();
  s.lost = lost;
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  auto quantile = [&](double q) {
    const double pos = q * static_cast<double>(samples.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, samples.size() - 1);
    return samples[i] + (pos - static_cast<double>(i)) * (samples[j] - samples[i]);
  };
  s.median_us = quantile(0.5);
  s.p99_us = quantile(0.99);
  double sum = 0;
  for (double v : samples) sum += v;
  s.mean_us = sum / static_cast<double>(samples.size());
  s.max_us = samples.back();
  return s;
}

int RunDdsBenchPong(int domain_id, double lifetime_s) {
  BlockTerminationSignals();
  TransportConfig config = DefaultTransportConfig();
  config.domain_id = domain_id;
  {
    Participant participant("alma_bench_pong_runtime", config);
    Publisher<alma::msg::JointState> pong(participant, kPongRuntime, kBenchQos);
    Subscription<alma::msg::JointState> ping(participant, kPingRuntime, kBenchQos,
                                             [&pong](const alma::msg::JointState& m) { pong.Publish(m); });
    std::atomic<RawEndpoints*> raw_ptr{nullptr};
    RawEndpoints raw("alma_bench_pong_raw", domain_id, kPingRaw, kPongRaw, [&raw_ptr](alma::msg::JointState& m) {
      if (RawEndpoints* r = raw_ptr.load(std::memory_order_acquire)) r->Write(m);
    });
    raw_ptr.store(&raw, std::memory_order_release);
    const auto start = std::chrono::steady_clock::now();
    while (WaitForTerminationSignal(100) == 0) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > lifetime_s) break;
    }
  }
  return 0;
}

DdsBenchResult RunDdsBench(const DdsBenchOptions& options) {
  BlockTerminationSignals();
  // Echo process first (it needs no threads of ours).
  const std::string domain = std::to_string(options.domain_id);
  const std::string lifetime = std::to_string(static_cast<int>(options.timeout_s * 4 + 600));
  std::vector<std::string> args = {options.executable, "bench", "dds", "--pong", "--domain", domain,
                                   "--lifetime", lifetime};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t empty;
  sigemptyset(&empty);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t child = -1;
  const int err = posix_spawn(&child, argv[0], nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (err != 0) throw std::runtime_error(std::string("cannot start the echo process: ") + std::strerror(err));
  struct ChildGuard {
    pid_t pid;
    ~ChildGuard() {
      if (pid <= 0) return;  // never signal a process group or every process
      kill(pid, SIGTERM);
      int status = 0;
      for (int i = 0; i < 200; ++i) {
        if (waitpid(pid, &status, WNOHANG) == pid) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
  } guard{child};

  DdsBenchResult result;
  std::vector<double> runtime_us, raw_us;
  size_t runtime_lost = 0, raw_lost = 0;
  {
    TransportConfig config = DefaultTransportConfig();
    config.domain_id = options.domain_id;
    ReplyWaiter runtime_waiter, raw_waiter;
    Participant participant("alma_bench_ping_runtime", config);
    Publisher<alma::msg::JointState> ping(participant, kPingRuntime, kBenchQos);
    Subscription<alma::msg::JointState> pong(participant, kPongRuntime, kBenchQos,
                                             [&](const alma::msg::JointState& m) { runtime_waiter.Arrived(m.header().seq()); });
    RawEndpoints raw("alma_bench_ping_raw", options.domain_id, kPongRaw, kPingRaw,
                     [&](alma::msg::JointState& m) { raw_waiter.Arrived(m.header().seq()); });

    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.timeout_s);
    while (ping.MatchedSubscriptions() == 0 || pong.MatchedPublishers() == 0 || raw.Matched() == 0) {
      int status = 0;
      if (child > 0 && waitpid(child, &status, WNOHANG) == child) throw std::runtime_error("the echo process exited early");
      if (std::chrono::steady_clock::now() > deadline) {
        throw std::runtime_error("no match with the echo process (runtime ping readers " +
                                 std::to_string(ping.MatchedSubscriptions()) + ", runtime pong writers " +
                                 std::to_string(pong.MatchedPublishers()) + ", raw pairs " +
                                 std::to_string(raw.Matched()) + "; participants known: " +
                                 std::to_string(DiscoveredParticipantInfo(participant).size()) + ", topics known: " +
                                 std::to_string(DiscoveredTopics(participant).size()) + ")");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    // The remote readers may be matched a little after our writers: send until the first reply comes back.
    alma::msg::JointState message{};
    for (size_t i = 0; i < alma::msg::NUM_JOINTS; ++i) message.q()[i] = 0.1 * static_cast<double>(i);
    uint64_t seq = 0;
    auto round_trip = [&](bool use_runtime, double& us) {
      FillHeader(message.header(), WallNowNs(), seq, "base");
      ReplyWaiter& waiter = use_runtime ? runtime_waiter : raw_waiter;
      const uint64_t t0 = NowNs();
      const bool sent = use_runtime ? ping.Publish(message) : raw.Write(message);
      const bool ok = sent && waiter.WaitFor(seq, std::chrono::milliseconds(1000));
      const uint64_t t1 = NowNs();
      ++seq;
      us = static_cast<double>(t1 - t0) * 1e-3;
      return ok;
    };
    double us = 0;
    for (bool use_runtime : {true, false}) {
      int ok = 0;
      while (ok < 5) {
        if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("the echo process does not answer");
        ok = round_trip(use_runtime, us) ? ok + 1 : 0;
      }
    }
    const int total = options.warmup + options.samples;
    int done_runtime = 0, done_raw = 0;
    bool use_runtime = true;
    int in_block = 0;
    while (done_runtime < total || done_raw < total) {
      if ((use_runtime && done_runtime >= total) || (!use_runtime && done_raw >= total)) use_runtime = !use_runtime;
      const bool ok = round_trip(use_runtime, us);
      int& done = use_runtime ? done_runtime : done_raw;
      if (!ok) {
        (use_runtime ? runtime_lost : raw_lost)++;
      } else {
        if (done >= options.warmup) (use_runtime ? runtime_us : raw_us).push_back(us);
        ++done;
      }
      if (++in_block >= options.block) {
        in_block = 0;
        use_runtime = !use_runtime;
      }
    }
  }
  result.runtime = Summarize(runtime_us, runtime_lost);
  result.raw = Summarize(raw_us, raw_lost);
  result.ratio_median = result.raw.median_us > 0 ? result.runtime.median_us / result.raw.median_us : 0.0;
  return result;
}

}  // namespace alma::runtime
