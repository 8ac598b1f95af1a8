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

/// Guards (and holds) alive; the handlers before the outermost, which it restores.  Atomic,
/// so that guards of two threads (e.g. two Python threads running campaigns) do not race on
/// the count; the outermost's saved handlers are restored whoever ends last.
std::atomic<int> g_guard_depth{0};
void (*g_old_int)(int) = SIG_DFL;
void (*g_old_term)(int) = SIG_DFL;

void install() {
  g_stop_signal.store(0);
  g_old_int = std::signal(SIGINT, on_stop_signal);
  g_old_term = std::signal(SIGTERM, on_stop_signal);
}

} // namespace

StopSignalGuard::StopSignalGuard() {
  if (g_guard_depth.fetch_add(1) == 0) install();
}

void hold_stop_signals() {
  if (g_guard_depth.fetch_add(1) == 0) install();
}

StopSignalGuard::~StopSignalGuard() {
  if (g_guard_depth.fetch_sub(1) != 1) return;
  std::signal(SIGINT, g_old_int);
  std::signal(SIGTERM, g_old_term);
}

} // namespace bipedmc
