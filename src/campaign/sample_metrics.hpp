// Per-sample metrics of a campaign: one fixed-size row per sample (src/campaign/README.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sim/simulation_result.hpp"

namespace bipedmc {

/// One metric: a named group of columns stored as /metrics/<name> (N x cols, or N when cols == 1).
struct MetricInfo {
  const char* name;
  int cols;
  int offset; ///< first value in SampleMetrics::values
  const char* units;
  const char* column_set; ///< "coords", "actuators", "links", "feet" or "" (one column)
  const char* description;
};

/// Indices of the metrics in kMetrics.
enum Metric : int {
  kMaxAbsE,
  kRmsE,
  kMaxAbsEDot,
  kMuRequired,
  kMuComBound,
  kMinNormalForce,
  kPeakTau,
  kTorqueTv,
  kKMinRealized,
  kDeltaDRatio,
  kNuRealized,
  kAlphaRequired,
  kAlphaMargin,
  kSOutsideFraction,
  kAlpha,
  kNuDesign,
  kFailureTime,
  kSteps,
  kRhsEvaluations,
  kWallTime,
  kNumMetrics
};

inline constexpr int kNumMetricValues =
    3 + 3 + 3 + 1 + 1 + 2 + 6 + 6 + 3 + 5 + 3 + 3 + 3 + 3 + 3 + 3 + 1 + 1 + 1 + 1;
extern const std::array<MetricInfo, kNumMetrics> kMetrics;

/// The names of the columns of a column set ("coords": kCoordNames, "actuators": kActuatorNames,
/// "links": kLinkNames, "feet": rear, front); empty for "" (a single column) and unknown sets.
std::vector<std::string> column_names(const char* column_set);

/// All metrics of one sample.  Values that do not exist for a failed sample are NaN, and the
/// sample's status says why.
struct SampleMetrics {
  SimStatus status = SimStatus::kOk;
  std::array<double, kNumMetricValues> values{};
  double& at(Metric m, int col = 0) { return values[static_cast<size_t>(kMetrics[m].offset + col)]; }
  double at(Metric m, int col = 0) const { return values[static_cast<size_t>(kMetrics[m].offset + col)]; }
};

/// Reduces a simulation to its metrics.  Tracking, contact and effort metrics need the
/// complete DSP (status ok or contact_lost); otherwise they are NaN and failure_time is the
/// last time reached.
void compute_metrics(const SimulationResult& r, SampleMetrics& out);

} // namespace bipedmc
