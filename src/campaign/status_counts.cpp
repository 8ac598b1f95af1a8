#include "campaign/status_counts.hpp"

#include "campaign/campaign_file.hpp"

namespace bipedmc {

StatusCounts StatusCounts::of(const std::vector<std::int64_t>& status) {
  StatusCounts c;
  c.add(status);
  return c;
}

void StatusCounts::add(const std::vector<std::int64_t>& status) {
  for (std::int64_t s : status) {
    if (s == kStatusPending) continue;
    ++done;
    if (s >= 0 && s < kNumSimStatus) ++counts[static_cast<size_t>(s)];
  }
}

} // namespace bipedmc
