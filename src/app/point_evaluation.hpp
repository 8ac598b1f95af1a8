// The points of a study's uncertainty box evaluated on the parallel loop: the one loop around
// point evaluation of the application's pipelines (sensitivity, rare events), slots by index, so
// that the results do not depend on the thread count (src/app/README.md).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "campaign/point.hpp"
#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

class Progress;

/// A point's metrics (as the robot runs; wall time measured) and its failure reason.
struct PointResult {
  SampleMetrics metrics;
  std::string message;
};

/// Evaluates points 0..n-1 (`point(i)`, called once per point on the thread that evaluates it)
/// on `threads` threads; result i in slot i.  `progress`, when given, is ticked after each point
/// (failed: status not ok).  Never throws for a failing simulation (its status says it).
std::vector<PointResult> evaluate_points(const CampaignStudy& study, long n,
                                         const std::function<Point(long)>& point, int threads,
                                         Progress* progress = nullptr);

} // namespace bipedmc
