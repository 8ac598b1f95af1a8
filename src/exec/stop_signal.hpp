// The SIGINT / SIGTERM stop request of the long runs (campaign, tune, ...): one flag of the
// process, set by the signal handler, polled between samples.  It lives here, not in one of
// the drivers, so that every driver reads the same flag without depending on another one.
#pragma once

#include <atomic>

namespace bipedmc {

/// Request to stop: the signal number, 0 while none arrived.  Set by the handler that
/// StopSignalGuard installs; tests and progress callbacks may store into it too.
extern std::atomic<int> g_stop_signal;

/// The stop request as a predicate, for parallel_for_samples and the drivers' loops.
inline bool stop_requested() {
  return g_stop_signal.load() != 0;
}

/// Routes SIGINT and SIGTERM to g_stop_signal (reset to 0) for its lifetime and restores
/// the previous handlers on destruction.  Install it before any output file exists, so that a
/// signal during the file's creation still stops the run cleanly.  Guards nest: only the
/// outermost resets the flag and installs and restores the handlers (hold_stop_signals below
/// makes every later guard an inner one); the handlers the outermost found are restored when
/// the last guard ends.
class StopSignalGuard {
public:
  StopSignalGuard();
  ~StopSignalGuard();
  StopSignalGuard(const StopSignalGuard&) = delete;
  StopSignalGuard& operator=(const StopSignalGuard&) = delete;
};

/// Routes SIGINT and SIGTERM to g_stop_signal (reset to 0) for the rest of the process, for
/// a command whose output file exists until it exits (campaign, tune): a signal between its
/// phases (samples, requirements, search) is seen by the next one instead of lost, and none,
/// not even during the process's own teardown after the command returned, kills it by the
/// default action with its file written (the run exits 128 + sig, or 0 when the work was
/// done).  The StopSignalGuards of the drivers are then inner ones.  For the command line's
/// main thread only; never in the Python module, whose interpreter outlives the call.
void hold_stop_signals();

} // namespace bipedmc
