#include "campaign/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <string>

namespace bipedmc {

Progress::Progress(long total, bool enabled, std::FILE* out, const char* unit)
    : total_(total), enabled_(enabled), tty_(isatty(fileno(out)) != 0), out_(out), unit_(unit),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

void Progress::update(long done, long failed) {
  if (!enabled_ || total_ == 0) return;
  const auto now = std::chrono::steady_clock::now();
  // A terminal gets a bar redrawn at most 5 times a second; a log a line every 10 s.
  const double interval = tty_ ? 0.2 : 10.0;
  if (std::chrono::duration<double>(now - last_).count() < interval) return;
  last_ = now;
  print(done, failed, false);
}

void Progress::finish(long done, long failed) {
  if (!enabled_) return;
  if (total_ == 0) { // e.g. a resume of a complete file: nothing ran, say so instead of "0/0"
    std::fprintf(out_, "progress: nothing to compute, all %s were already done\n", unit_);
    std::fflush(out_);
    return;
  }
  print(done, failed, true);
}

void Progress::tick(bool failed) {
  const std::lock_guard<std::mutex> lock(tick_mutex_);
  ++ticked_;
  ticked_failed_ += failed ? 1 : 0;
  update(ticked_, ticked_failed_);
}

void Progress::finish_ticks() {
  const std::lock_guard<std::mutex> lock(tick_mutex_);
  finish(ticked_, ticked_failed_);
}

void Progress::print(long done, long failed, bool final) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(total_ - done) / rate : 0.0;
  const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  char line[256];
  if (total_ < 0) {
    std::snprintf(line, sizeof line, "%ld %s, %.1f %s/s, %ld failed, elapsed %.0f s", done, unit_, rate,
                  unit_, failed, elapsed);
    if (tty_)
      std::fprintf(out_, "\r%s\033[K%s", line, final ? "\n" : "");
    else
      std::fprintf(out_, "progress: %s\n", line);
    std::fflush(out_);
    return;
  }
  std::snprintf(line, sizeof line, "%ld/%ld %s (%.1f%%), %.1f %s/s, %ld failed, elapsed %.0f s, ETA %.0f s",
                done, total_, unit_, 100.0 * frac, rate, unit_, failed, elapsed, eta);
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::floor(frac * kWidth));
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(kWidth - filled), '.');
    std::fprintf(out_, "\r[%s] %s\033[K%s", bar.c_str(), line, final ? "\n" : "");
  } else {
    std::fprintf(out_, "progress: %s\n", line);
  }
  std::fflush(out_);
}

} // namespace bipedmc
