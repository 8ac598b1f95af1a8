// How many samples of a campaign are done, per status: the one count the driver, the report
// and the comparison share.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sim/simulation_result.hpp"

namespace bipedmc {

struct StatusCounts {
  long done = 0;                            ///< samples whose status is not pending
  std::array<long, kNumSimStatus> counts{}; ///< per status code, over the done samples
  long ok() const { return counts[static_cast<size_t>(SimStatus::kOk)]; }
  long failed() const { return done - ok(); } ///< done samples that did not end ok

  /// Counts the status column of a campaign file (-1 pending, else a SimStatus code).
  static StatusCounts of(const std::vector<std::int64_t>& status);
  /// Adds the counts of more status codes (a block of the column).
  void add(const std::vector<std::int64_t>& status);
};

/// True for the statuses whose trajectory covers the whole DSP (ok, contact_lost): the samples
/// with tracking, contact and effort metrics.
bool complete_trajectory(std::int64_t status);

} // namespace bipedmc
