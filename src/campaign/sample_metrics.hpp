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
  kChatterFrequency,
  kTorqueLimitActive,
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
    3 + 3 + 3 + 1 + 1 + 2 + 6 + 6 + 6 + 6 + 3 + 5 + 3 + 3 + 3 + 3 + 3 + 3 + 1 + 1 + 1 + 1;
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

/// Dominant oscillation frequency of a sampled signal x(t_k) [Hz]: the number of reversals of the
/// direction of change (increments below 1e-12 max|x| are skipped) over 2 (t_N - t_0).  A sine
/// of frequency f sampled finely gives f (two reversals per period); a torque chattering at
/// every control instant of rate f_c gives f_c / 2 when the grid contains every instant.  It
/// resolves at most 1 / (2 dt) on a grid of step dt.  0 for fewer than 3 points.
double chatter_frequency(const Eigen::VectorXd& t, const Eigen::Ref<const Eigen::VectorXd>& x);

/// Fraction of the samples with |x_k| >= (1 - 1e-12) limit; 0 when limit <= 0 (unlimited).
double limit_active_fraction(const Eigen::Ref<const Eigen::VectorXd>& x, double limit);

/// Reduces a simulation to its metrics.  Tracking, contact and effort metrics are those of the
/// rows the run recorded: the whole DSP (status ok), or the rows up to the one showing a slip or
/// a lost contact (is_contact_failure: censored values, known only as far as the run went; or the
/// whole DSP of a run with the contact held); for the other failures they are NaN.
/// failure_time is the time of the failure row, else the last time reached.
void compute_metrics(const SimulationResult& r, SampleMetrics& out);

} // namespace bipedmc
