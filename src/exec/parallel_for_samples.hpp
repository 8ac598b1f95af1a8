// The one OpenMP loop of bipedmc: independent items (campaign samples, tune pairs, box points
// of the design, candidates of a worst-case search) computed on a team of threads.
//
// What every caller relies on:
//  * deterministic placement: body(i) writes only the result slot of item i, so the results
//    do not depend on the thread count or on the schedule;
//  * a stop predicate checked before each item: items not started when it turns true are
//    skipped (they stay "pending" for the caller), items in flight finish;
//  * exceptions do not cross the OpenMP region (that would std::terminate): the first one
//    stops the loop like the predicate, and the one of the lowest index among the items that
//    threw is rethrown on the calling thread once every thread has left the region;
//  * a tick after each item run by OpenMP thread 0, which is the calling thread: the only
//    place of the loop that may do I/O or MPI (MPI_THREAD_FUNNELED).
// Items are pure functions of their index and of read-only inputs, so no per-thread workspace
// is needed today; a caller that wants one indexes an array of omp_get_max_threads() entries
// with omp_get_thread_num() inside body.
// Header-only and templated on the callables: no std::function and no heap allocation per
// call (the design calls it once per step of its compass search).
#pragma once

#include <omp.h>

#include <atomic>
#include <exception>
#include <limits>
#include <mutex>

namespace bipedmc {

/// How the items are spread over the threads.  Items differ in cost, so the schedule is
/// dynamic; chunk > 1 amortises the scheduling of cheap items.  Neither changes results.
struct LoopSchedule {
  int threads = 1; ///< team size; <= 0 is taken as 1 (resolve 0 = "all cores" with thread_count)
  int chunk = 1;   ///< items handed out at a time; <= 0 is taken as 1
};

/// Default stop predicate: run every item.
struct NeverStop {
  bool operator()() const { return false; }
};

/// Default tick: nothing.
struct NoTick {
  void operator()(long /*finished*/) const {}
};

/// Runs body(i) for every i in [0, n) on schedule.threads threads and returns how many items
/// ran (n unless `stop` turned true or an item threw).  stop() is called by every thread,
/// before each item, and must be thread-safe (an atomic load).  tick(finished) is called by
/// the calling thread after each of its items with the items finished so far by the team.
/// Rethrows the exception of the lowest-index item that threw (tick's own exceptions count
/// as their item's).
template <class Body, class Stop = NeverStop, class Tick = NoTick>
long parallel_for_samples(long n, const LoopSchedule& schedule, Body&& body, Stop&& stop = Stop{},
                          Tick&& tick = Tick{}) {
  const int threads = schedule.threads > 0 ? schedule.threads : 1;
  const int chunk = schedule.chunk > 0 ? schedule.chunk : 1;
  std::atomic<long> finished{0};
  std::atomic<bool> thrown{false};
  std::mutex error_mutex;
  std::exception_ptr error;
  long error_index = std::numeric_limits<long>::max();
#pragma omp parallel for schedule(dynamic, chunk) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    if (thrown.load(std::memory_order_relaxed) || stop()) continue;
    try {
      body(i);
      const long done = ++finished;
      if (omp_get_thread_num() == 0) tick(done);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (i < error_index) {
        error_index = i;
        error = std::current_exception();
      }
      thrown.store(true, std::memory_order_relaxed);
    }
  }
  if (error) std::rethrow_exception(error);
  return finished.load();
}

} // namespace bipedmc
