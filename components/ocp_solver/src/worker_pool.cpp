#include "worker_pool.hpp"

namespace alma::ocp::internal {

WorkerPool::WorkerPool(int threads) : size_(threads < 1 ? 1 : threads) {
  threads_.reserve(size_ - 1);
  for (int w = 1; w < size_; ++w) threads_.emplace_back([this, w] { WorkLoop(w); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void WorkerPool::Drain(int worker) {
  for (int task = next_.fetch_add(1, std::memory_order_relaxed); task < count_;
       task = next_.fetch_add(1, std::memory_order_relaxed)) {
    call_(ctx_, task, worker);
  }
}

void WorkerPool::RunImpl(int count, Call call, void* ctx) {
  if (count <= 0) return;
  if (size_ == 1 || count == 1) {
    for (int task = 0; task < count; ++task) call(ctx, task, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    ctx_ = ctx;
    count_ = count;
    next_.store(0, std::memory_order_relaxed);
    busy_ = size_ - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  Drain(0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [this] { return busy_ == 0; });
}

void WorkerPool::WorkLoop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    Drain(worker);
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last = (--busy_ == 0);
    }
    if (last) done_cv_.notify_one();
  }
}

}  // namespace alma::ocp::internal
