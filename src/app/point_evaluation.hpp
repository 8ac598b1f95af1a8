// The points of a study's uncertainty box evaluated on the parallel loop: the one loop around
// point evaluation of the application's pipelines (sensitivity, rare events), slots by index, so
// that the results do not depend on the thread count (src/app/README.md).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

class Progress;

/// A point of the study's box: its 26 sampled values, implementation factors (NaN: the
/// study's) and the index of its sensing-noise stream (campaign.seed, stream).  A campaign
/// sample i is Point::sample(sampler, i); a point that is no sample (a search's, a Sobol'
/// design's) is Point::free(v): the study's implementation, stream 0.
struct Point {
  std::array<double, kNumSampled> values{};
  FactorValues factors = no_factors();
  std::uint64_t stream = 0;

  static Point sample(const Sampler& sampler, long i) {
    return Point{sampler.sample(i), sampler.factor_values(i), static_cast<std::uint64_t>(i)};
  }
  static Point free(const std::array<double, kNumSampled>& v) { return Point{v, no_factors(), 0}; }
};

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
