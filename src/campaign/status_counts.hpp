// How many samples of a campaign are done, per status: the one count the driver, the report
// and the comparison share.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "sim/simulation_result.hpp"

namespace bipedmc {

/// The status a stored code stands for: -1 (pending) and a code outside the table have none, so
/// that no reader casts an unchecked value (the class tests of sim/simulation_result.hpp take it).
inline std::optional<SimStatus> status_of(std::int64_t code) {
  if (code < 0 || code >= kNumSimStatus) return std::nullopt;
  return static_cast<SimStatus>(code);
}

struct StatusCounts {
  long done = 0;                            ///< samples whose status is not pending
  std::array<long, kNumSimStatus> counts{}; ///< per status code, over the done samples
  long ok() const { return counts[static_cast<size_t>(SimStatus::kOk)]; }
  long failed() const { return done - ok(); } ///< done samples that did not end ok
  /// Done samples the offline design of (20)-(21) gave no controller (is_design_failure).
  long design_failures() const {
    return counts[static_cast<size_t>(SimStatus::kDesignInfeasible)] +
           counts[static_cast<size_t>(SimStatus::kDesignUnreachable)];
  }
  long with_controller() const { return done - design_failures(); } ///< done samples with a controller
  long closed_loop_failures() const { return failed() - design_failures(); }

  /// Counts the status column of a campaign file (-1 pending, else a SimStatus code).
  static StatusCounts of(const std::vector<std::int64_t>& status);
  /// Adds the counts of more status codes (a block of the column).
  void add(const std::vector<std::int64_t>& status);
};

} // namespace bipedmc
