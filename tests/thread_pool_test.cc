// ThreadPool and ParallelFor: every item exactly once, the fixed chunks
// (whatever thread runs them), many jobs in a row, and a caller that does
// not wait for a worker that never started.
#include "ceres_asker/internal/thread_pool.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

TEST(ThreadPool, EveryItemRunsOnceInItsChunk) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.num_threads(), threads);
    for (int n : {0, 1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> seen(n);
      std::vector<int> chunk_of(n, -1);
      ParallelFor(&pool, n, [&](int c, int i) {
        seen[i].fetch_add(1);
        chunk_of[i] = c;
      });
      const int chunks = std::max(1, std::min(threads, n));
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(seen[i].load(), 1) << "threads " << threads << " n " << n << " i " << i;
        // Contiguous chunks of n / chunks, the first n % chunks one more.
        const int q = n / chunks, r = n % chunks;
        int expected = 0;
        for (int c = 0, begin = 0; c < chunks; ++c) {
          const int end = begin + q + (c < r ? 1 : 0);
          if (i >= begin && i < end) expected = c;
          begin = end;
        }
        EXPECT_EQ(chunk_of[i], expected);
      }
    }
  }
}

TEST(ThreadPool, ManyJobsInARowAndAMaximumNumberOfChunks) {
  ThreadPool pool(2);
  long long total = 0;
  std::vector<long long> per_chunk(2);
  for (int job = 0; job < 20000; ++job) {
    per_chunk[0] = per_chunk[1] = 0;
    ParallelFor(&pool, 64, [&](int c, int i) { per_chunk[c] += i; });
    total += per_chunk[0] + per_chunk[1];
  }
  EXPECT_EQ(total, 20000LL * (63 * 64 / 2));
  int max_chunk = -1;
  ParallelFor(&pool, 100, 1, [&](int c, int) { max_chunk = std::max(max_chunk, c); });
  EXPECT_EQ(max_chunk, 0);
  ParallelFor(nullptr, 5, [&](int c, int) { EXPECT_EQ(c, 0); });
}

// The caller takes every chunk nobody has started: a job of two chunks
// where the first chunk blocks until the second has run cannot deadlock,
// whichever thread takes which.
TEST(ThreadPool, TheCallerRunsWhatTheWorkersHaveNotTaken) {
  ThreadPool pool(2);
  for (int round = 0; round < 200; ++round) {
    std::atomic<bool> second_done{false};
    std::atomic<int> ran{0};
    ParallelFor(&pool, 2, [&](int, int i) {
      if (i == 1) {
        second_done = true;
      } else {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (!second_done && std::chrono::steady_clock::now() < deadline) {
          std::this_thread::yield();
        }
      }
      ran.fetch_add(1);
    });
    ASSERT_EQ(ran.load(), 2);
    ASSERT_TRUE(second_done.load());
  }
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
