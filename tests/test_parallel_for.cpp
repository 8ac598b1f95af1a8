// parallel_for_samples (src/exec/parallel_for_samples.hpp): results equal the serial loop's for
// 1..4 threads and any chunk, the stop predicate skips the items not started, exceptions reach
// the calling thread (the lowest index that threw), the tick runs on the calling thread only.
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "exec/parallel_for_samples.hpp"
#include "exec/thread_count.hpp"

namespace bipedmc {
namespace {

/// An item whose cost varies with its index (so a dynamic schedule reorders them).
double item(long i) {
  double x = static_cast<double>(i) * 0.001;
  for (long k = 0; k < (i % 7) * 200; ++k)
    x = std::sin(x) + 1e-3 * static_cast<double>(k);
  return x;
}

TEST(ParallelForSamples, EqualsTheSerialLoopForAnyThreadCountAndChunk) {
  const long n = 1000;
  std::vector<double> serial(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    serial[static_cast<size_t>(i)] = item(i);
  for (int threads = 1; threads <= 4; ++threads) {
    for (int chunk : {1, 16}) {
      std::vector<double> out(static_cast<size_t>(n), -1.0);
      const long ran =
          parallel_for_samples(n, {threads, chunk}, [&](long i) { out[static_cast<size_t>(i)] = item(i); });
      EXPECT_EQ(ran, n);
      EXPECT_EQ(out, serial) << threads << " threads, chunk " << chunk; // bit for bit
    }
  }
}

TEST(ParallelForSamples, NothingToDo) {
  EXPECT_EQ(parallel_for_samples(0, {2, 1}, [](long) { FAIL(); }), 0);
}

TEST(ParallelForSamples, StopSkipsTheItemsNotStarted) {
  for (int threads = 1; threads <= 4; ++threads) {
    const long n = 400;
    std::vector<char> done(static_cast<size_t>(n), 0);
    std::atomic<long> started{0};
    std::atomic<bool> stop{false};
    const long ran = parallel_for_samples(
        n, {threads, 1},
        [&](long i) {
          if (++started >= 20) stop.store(true);
          done[static_cast<size_t>(i)] = 1;
        },
        [&] { return stop.load(); });
    long marked = 0;
    for (char d : done)
      marked += d;
    EXPECT_EQ(ran, marked);
    EXPECT_GE(ran, 20);
    EXPECT_LE(ran, 20 + threads - 1) << threads << " threads"; // only the items in flight finish
  }
  // Stopped from the start: nothing runs.
  EXPECT_EQ(parallel_for_samples(
                50, {3, 1}, [](long) { FAIL(); }, [] { return true; }),
            0);
}

TEST(ParallelForSamples, AnExceptionReachesTheCallingThread) {
  for (int threads = 1; threads <= 4; ++threads) {
    std::atomic<long> ran{0};
    try {
      parallel_for_samples(1000, {threads, 1}, [&](long i) {
        ++ran;
        if (i == 37 || i == 38) throw std::runtime_error("item " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      // 38 can only be reported when 37 did not run (it starts after 37 in every schedule).
      const std::string what = e.what();
      EXPECT_TRUE(what == "item 37" || what == "item 38") << what;
    }
    // One thread: nothing after the item that threw.  More threads: the items in flight and
    // the ones already run (under load the other threads may run all of them first).
    if (threads == 1) {
      EXPECT_EQ(ran.load(), 38) << "the loop went on after the exception";
    }
  }
  // The type is kept.
  EXPECT_THROW(parallel_for_samples(10, {2, 1},
                                    [](long i) {
                                      if (i == 3) throw std::out_of_range("3");
                                    }),
               std::out_of_range);
}

TEST(ParallelForSamples, TheTickRunsOnTheCallingThreadOnly) {
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<long> ticks{0}, elsewhere{0};
  long last = 0;
  bool increasing = true;
  // Items of 1 ms: every thread of the team, the caller included, gets some of the 60.
  const long ran = parallel_for_samples(
      60, {3, 1}, [](long) { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }, NeverStop{},
      [&](long finished) {
        ++ticks;
        if (std::this_thread::get_id() != caller) ++elsewhere;
        increasing = increasing && finished > last;
        last = finished;
      });
  EXPECT_EQ(ran, 60);
  EXPECT_GT(ticks.load(), 0);
  EXPECT_EQ(elsewhere.load(), 0);
  EXPECT_TRUE(increasing);
  // A tick that throws ends the loop like an item that throws (one thread: the caller runs them all).
  EXPECT_THROW(parallel_for_samples(
                   100, {1, 1}, [](long) {}, NeverStop{}, [](long) { throw std::runtime_error("tick"); }),
               std::runtime_error);
}

TEST(ThreadCount, CommandLineThenStudyThenAllCores) {
  EXPECT_EQ(thread_count(3, 2), 3);
  EXPECT_EQ(thread_count(0, 2), 2);
  EXPECT_EQ(thread_count(0, 0), omp_get_max_threads());
  EXPECT_EQ(thread_count(0), omp_get_max_threads());
}

} // namespace
} // namespace bipedmc
