#include "campaign/status_counts.hpp"

#include "campaign/campaign_file.hpp"

namespace bipedmc {

StatusCounts StatusCounts::of(const std::vector<std::int64_t>& status) {
  StatusCounts c;
  for (std::int64_t s : status) {
    if (s == kStatusPending) continue;
    ++c.done;
    if (s >= 0 && s < kNumSimStatus) ++c.counts[static_cast<size_t>(s)];
  }
  return c;
}

bool complete_trajectory(std::int64_t status) {
  return status == static_cast<std::int64_t>(SimStatus::kOk) ||
         status == static_cast<std::int64_t>(SimStatus::kContactLost);
}

} // namespace bipedmc
