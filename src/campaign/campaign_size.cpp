#include "campaign/campaign_size.hpp"

#include <sys/statvfs.h>

#include <cstdio>
#include <filesystem>
#include <limits>

#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

namespace {

/// The fixed part of a campaign file: root attributes with the study text, the study groups
/// and the headers of every dataset.  Measured 150-180 kB with the studies of studies/ (a
/// 1-sample campaign of each); rounded up, plus the study text once more, which is stored
/// as an attribute.
constexpr std::uint64_t kFixedBytes = 256 * 1024;

} // namespace

std::uint64_t campaign_bytes_per_sample(int factor_columns) {
  std::uint64_t bytes =
      (static_cast<std::uint64_t>(kNumSampled) + static_cast<std::uint64_t>(factor_columns)) *
          sizeof(double) +
      sizeof(std::int64_t) + kMessageWidth;
  for (const MetricInfo& m : kMetrics)
    bytes += static_cast<std::uint64_t>(m.cols) * sizeof(double);
  return bytes;
}

std::uint64_t estimate_campaign_bytes(long samples, int factor_columns) {
  const std::uint64_t n = samples > 0 ? static_cast<std::uint64_t>(samples) : 0;
  const std::uint64_t per = campaign_bytes_per_sample(factor_columns);
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  if (n > (max - kFixedBytes) / per) return max;
  return kFixedBytes + n * per;
}

namespace {

std::string directory_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

} // namespace

std::optional<std::uint64_t> free_bytes_beside(const std::string& path) {
  const std::string dir = directory_of(path);
  struct statvfs st {};
  if (::statvfs(dir.c_str(), &st) != 0) return std::nullopt;
  return static_cast<std::uint64_t>(st.f_bavail) * static_cast<std::uint64_t>(st.f_frsize);
}

std::string format_bytes(std::uint64_t bytes) {
  static const char* const kUnits[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1000.0 && unit < 6) {
    value /= 1000.0;
    ++unit;
  }
  char text[32];
  if (unit == 0)
    std::snprintf(text, sizeof text, "%llu B", static_cast<unsigned long long>(bytes));
  else
    std::snprintf(text, sizeof text, "%.3g %s", value, kUnits[unit]);
  return text;
}

void check_campaign_fits(const std::string& path, long samples, int factor_columns) {
  const std::optional<std::uint64_t> free = free_bytes_beside(path);
  if (!free) return; // the directory cannot be asked: creating the file will say why
  const std::uint64_t need = estimate_campaign_bytes(samples, factor_columns);
  if (need <= *free) return;
  throw CampaignTooLarge("cannot create " + path + ": a campaign of " + std::to_string(samples) +
                         " samples needs about " + format_bytes(need) + " (" +
                         std::to_string(campaign_bytes_per_sample(factor_columns)) + " B per sample), and " +
                         directory_of(path) + " has " + format_bytes(*free) +
                         " free: reduce --samples or write elsewhere");
}

} // namespace bipedmc
