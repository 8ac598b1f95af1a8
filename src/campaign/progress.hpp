// Progress of a long campaign on stderr: a bar when stderr is a terminal, plain lines otherwise.
#pragma once

#include <chrono>
#include <cstdio>
#include <mutex>

namespace bipedmc {

class Progress {
public:
  /// total: items this run must compute (-1: not known in advance, e.g. the levels of subset
  /// simulation: no percentage, no ETA); `enabled` false prints nothing; `unit` names the
  /// items in the output ("samples" for a campaign, "simulations" for a tune sweep).
  Progress(long total, bool enabled, std::FILE* out = stderr, const char* unit = "samples");
  /// done samples so far (of this run), failed among them.
  void update(long done, long failed);
  void finish(long done, long failed);
  /// For parallel loops (thread-safe): one more item done, `failed` if it failed; finish_ticks()
  /// prints the final line of the items ticked.
  void tick(bool failed = false);
  void finish_ticks();

private:
  void print(long done, long failed, bool final);
  long total_;
  bool enabled_;
  bool tty_;
  std::FILE* out_;
  const char* unit_;
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex tick_mutex_;
  long ticked_ = 0, ticked_failed_ = 0;
};

} // namespace bipedmc
