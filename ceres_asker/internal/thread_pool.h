// The threads of one solve, and a parallel loop that degrades gracefully on
// a loaded machine.
//
// Why not OpenMP: a `#pragma omp parallel for` ends in a barrier that waits
// for every thread of the team. On a machine busier than its cores (the
// shared 2-core machines this runs on, with other builds beside it), a
// thread that the kernel has not scheduled yet holds everybody at that
// barrier for up to a time slice; measured with ITERATIVE_SCHUR on
// Ladybug-49 at load ≈ 7: 0.57 s per iteration with 2 threads against
// 0.046 s with 1. Here the caller takes part in the work and waits only for
// chunks that a worker has actually started: a worker that has not woken
// up by the time the caller is done costs nothing, so two threads are never
// much slower than one.
//
// Determinism: ParallelFor splits [0, n) into a fixed number of contiguous
// chunks (one per thread, as OpenMP's static schedule does) whatever thread
// runs them, so per-chunk accumulators summed in chunk order give the same
// bits every run.
//
// Workers sleep on a condition variable between jobs (no spinning). Run()
// allocates nothing.
#ifndef CERES_ASKER_INTERNAL_THREAD_POOL_H_
#define CERES_ASKER_INTERNAL_THREAD_POOL_H_

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace ceres_asker {
namespace internal {

class ThreadPool {
 public:
  // num_threads − 1 workers (none for num_threads ≤ 1).
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls call(context, chunk) once for every chunk in [0, num_chunks), on
  // the calling thread and the workers; returns when all have returned.
  // Not reentrant: call must not use this pool.
  void Run(int num_chunks, void (*call)(void* context, int chunk), void* context);

 private:
  void WorkerLoop();
  // Runs chunks of the current job until none is left.
  void Drain();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable work_ready_, work_done_;
  // The current job (under mutex_, except the counters).
  void (*call_)(void*, int) = nullptr;
  void* context_ = nullptr;
  int num_chunks_ = 0;
  std::atomic<int> next_chunk_{0};
  std::atomic<int> finished_chunks_{0};
  int active_workers_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
};

// fn(chunk, i) for every i in [0, n), in min(n, threads, max_chunks)
// contiguous chunks (chunk c gets n / chunks items, the first n % chunks one
// more); pool may be null (then one chunk, in order).
template <typename F>
void ParallelFor(ThreadPool* pool, int n, int max_chunks, F&& fn) {
  const int threads = pool == nullptr ? 1 : pool->num_threads();
  const int chunks = std::max(1, std::min({threads, n, max_chunks}));
  if (chunks == 1) {
    for (int i = 0; i < n; ++i) fn(0, i);
    return;
  }
  struct Context {
    F* fn;
    int n, chunks;
  } context{&fn, n, chunks};
  pool->Run(
      chunks,
      [](void* p, int c) {
        const Context& ctx = *static_cast<Context*>(p);
        const int q = ctx.n / ctx.chunks, r = ctx.n % ctx.chunks;
        const int begin = c * q + std::min(c, r);
        const int end = begin + q + (c < r ? 1 : 0);
        for (int i = begin; i < end; ++i) (*ctx.fn)(c, i);
      },
      &context);
}

template <typename F>
void ParallelFor(ThreadPool* pool, int n, F&& fn) {
  ParallelFor(pool, n, n, std::forward<F>(fn));
}

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_THREAD_POOL_H_
