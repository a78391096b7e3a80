#pragma once
// Persistent worker pool: `threads - 1` background threads plus the calling thread (worker 0).
// Run(count, fn) calls fn(task, worker) for every task in [0, count) and returns when all are done.
// No allocation and no thread creation per Run(): the callable is passed by reference.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace alma::ocp::internal {

class WorkerPool {
 public:
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int Size() const { return size_; }

  template <class F>
  void Run(int count, F& fn) {
    RunImpl(count, &Trampoline<F>, static_cast<void*>(&fn));
  }

 private:
  using Call = void (*)(void*, int, int);
  template <class F>
  static void Trampoline(void* ctx, int task, int worker) {
    (*static_cast<F*>(ctx))(task, worker);
  }
  void RunImpl(int count, Call call, void* ctx);
  void WorkLoop(int worker);
  void Drain(int worker);

  int size_ = 1;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  int busy_ = 0;
  int count_ = 0;
  std::atomic<int> next_{0};
  Call call_ = nullptr;
  void* ctx_ = nullptr;
};

}  // namespace alma::ocp::internal
