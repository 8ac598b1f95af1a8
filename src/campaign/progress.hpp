// Progress of a long campaign on stderr: a bar when stderr is a terminal, plain lines otherwise.
#pragma once

#include <chrono>
#include <cstdio>

namespace bipedmc {

class Progress {
public:
  /// total: items this run must compute; `enabled` false prints nothing; `unit` names the
  /// items in the output ("samples" for a campaign, "simulations" for a tune sweep).
  Progress(long total, bool enabled, std::FILE* out = stderr, const char* unit = "samples");
  /// done samples so far (of this run), failed among them.
  void update(long done, long failed);
  void finish(long done, long failed);

private:
  void print(long done, long failed, bool final);
  long total_;
  bool enabled_;
  bool tty_;
  std::FILE* out_;
  const char* unit_;
  std::chrono::steady_clock::time_point start_, last_;
};

} // namespace bipedmc
