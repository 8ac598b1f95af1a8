#include "exec/stop_signal.hpp"

#include <csignal>

namespace bipedmc {

std::atomic<int> g_stop_signal{0};

namespace {

// std::atomic<int> is lock-free on every platform we build for, so storing into it is
// async-signal-safe.
extern "C" void on_stop_signal(int sig) {
  g_stop_signal.store(sig);
}

/// Guards alive (on the main thread): the handlers are the outermost one's business.
int g_guard_depth = 0;

} // namespace

StopSignalGuard::StopSignalGuard() : old_int_(nullptr), old_term_(nullptr) {
  if (g_guard_depth++ > 0) return;
  g_stop_signal.store(0);
  old_int_ = std::signal(SIGINT, on_stop_signal);
  old_term_ = std::signal(SIGTERM, on_stop_signal);
}

void hold_stop_signals() {
  if (g_guard_depth++ > 0) return;
  g_stop_signal.store(0);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

StopSignalGuard::~StopSignalGuard() {
  if (--g_guard_depth > 0) return;
  std::signal(SIGINT, old_int_);
  std::signal(SIGTERM, old_term_);
}

} // namespace bipedmc
