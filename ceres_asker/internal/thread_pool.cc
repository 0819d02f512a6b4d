#include "ceres_asker/internal/thread_pool.h"

namespace ceres_asker {
namespace internal {

ThreadPool::ThreadPool(int num_threads) {
  for (int t = 1; t < num_threads; ++t) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Drain() {
  for (int c = next_chunk_.fetch_add(1); c < num_chunks_; c = next_chunk_.fetch_add(1)) {
    call_(context_, c);
    if (finished_chunks_.fetch_add(1) + 1 == num_chunks_) {
      std::lock_guard<std::mutex> lock(mutex_);
      work_done_.notify_all();
    }
  }
}

void ThreadPool::Run(int num_chunks, void (*call)(void*, int), void* context) {
  if (num_chunks <= 0) return;
  if (workers_.empty() || num_chunks == 1) {
    for (int c = 0; c < num_chunks; ++c) call(context, c);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    context_ = context;
    num_chunks_ = num_chunks;
    next_chunk_.store(0);
    finished_chunks_.store(0);
    ++generation_;
  }
  work_ready_.notify_all();
  Drain();
  std::unique_lock<std::mutex> lock(mutex_);
  // Every chunk has been taken; wait for those still running, and for the
  // workers that joined this job to leave it before it is cleared.
  work_done_.wait(lock, [this] {
    return finished_chunks_.load() == num_chunks_ && active_workers_ == 0;
  });
  call_ = nullptr;
  context_ = nullptr;
  num_chunks_ = 0;
}

void ThreadPool::WorkerLoop() {
  std::uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    work_ready_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    // A late wake-up after the job was done (and cleared) joins nothing.
    if (call_ == nullptr) continue;
    ++active_workers_;
    lock.unlock();
    Drain();
    lock.lock();
    --active_workers_;
    if (active_workers_ == 0) work_done_.notify_all();
  }
}

}  // namespace internal
}  // namespace ceres_asker
