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

namespace detail {
/// The table of every metric, in Metric order: each one's columns are stated here once, and the
/// offsets and kNumMetricValues follow from them.
constexpr std::array<MetricInfo, kNumMetrics> metric_table() {
  std::array<MetricInfo, kNumMetrics> t = {{
      {"max_abs_e", 3, 0, "m, m, rad", "coords", "max over the DSP of |e_i|, e = p - p_d"},
      {"rms_e", 3, 0, "m, m, rad", "coords", "root mean square of e_i over the output grid"},
      {"max_abs_e_dot", 3, 0, "m/s, m/s, rad/s", "coords", "max over the DSP of |de_i/dt|"},
      {"mu_required", 1, 0, "1", "", "max over the DSP and both feet of |F_x| / F_y (+inf: contact lost)"},
      {"mu_com_bound", 1, 0, "1", "",
       "max over the DSP of |F_x| / F_y of the total ground force: the least mu any split between the feet "
       "needs"},
      {"min_normal_force", 2, 0, "N", "feet",
       "min over the DSP of the normal force at the rear and front foot"},
      {"peak_tau", 6, 0, "N m", "actuators", "max over the DSP of |tau_j|"},
      {"torque_tv", 6, 0, "N m", "actuators", "total variation of tau_j on the output grid (chattering)"},
      {"chatter_frequency", 6, 0, "Hz", "actuators",
       "reversals of the direction of change of tau_j on the output grid / (2 x duration): its dominant "
       "oscillation frequency, resolved up to 1/(2 dt_output)"},
      {"torque_limit_active", 6, 0, "1", "actuators",
       "fraction of output times with |tau_j| at its limit (implementation.torque_limit; 0 unlimited)"},
      {"k_min_realized", 3, 0, "1", "coords",
       "min over the DSP of K_ii, K = C C_hat^- (realized K_min of (20))"},
      {"delta_D_ratio", 5, 0, "1", "links", "max over the DSP of |Delta_D,k| / eta_k (> 1: eta too small)"},
      {"nu_realized", 3, 0, "1", "coords",
       "max over the DSP of (|(C Delta_D)_i| + coupling_i) / (K_ii ((|C_hat| eta)_i + sigma_i)), realized nu "
       "of (20)"},
      {"alpha_required", 3, 0, "s/m, s/m, s/rad", "coords",
       "atanh(nu_realized_i) / epsilon_i, the alpha (21) needs (+inf when nu_realized_i >= 1)"},
      {"alpha_margin", 3, 0, "1", "coords", "alpha_i / alpha_required_i (>= 1: the design holds)"},
      {"s_outside_fraction", 3, 0, "1", "coords",
       "fraction of output times after the first entry into |s_i| <= epsilon_i with |s_i| > epsilon_i"},
      {"alpha", 3, 0, "s/m, s/m, s/rad", "coords",
       "tanh slopes the controller used (from (21) if the study asks)"},
      {"nu_design", 3, 0, "1", "coords",
       "nu_i of (20) of the design, max along the reference (estimated model)"},
      {"failure_time", 1, 0, "s", "",
       "time of a failed sample's failure: the output row showing its slip or lost contact, else the last "
       "output time reached (NaN when ok)"},
      {"steps", 1, 0, "1", "", "accepted integrator steps"},
      {"rhs_evaluations", 1, 0, "1", "", "right-hand-side evaluations"},
      {"wall_time", 1, 0, "s", "", "wall time of the sample (the only non-reproducible value)"},
  }};
  int offset = 0;
  for (auto& m : t) {
    m.offset = offset;
    offset += m.cols;
  }
  return t;
}
constexpr bool same_name(const char* a, const char* b) {
  while (*a != '\0' && *a == *b)
    ++a, ++b;
  return *a == *b;
}
} // namespace detail

/// Every metric: name, columns, offset, units, column set, definition.
inline constexpr std::array<MetricInfo, kNumMetrics> kMetrics = detail::metric_table();
/// The values of one sample's row, from the table (no sum written by hand).
inline constexpr int kNumMetricValues = kMetrics[kNumMetrics - 1].offset + kMetrics[kNumMetrics - 1].cols;
// The table is in Metric order (a row out of place would give one metric another's columns).
static_assert(detail::same_name(kMetrics[kMaxAbsE].name, "max_abs_e"));
static_assert(detail::same_name(kMetrics[kMuRequired].name, "mu_required"));
static_assert(detail::same_name(kMetrics[kPeakTau].name, "peak_tau"));
static_assert(detail::same_name(kMetrics[kChatterFrequency].name, "chatter_frequency"));
static_assert(detail::same_name(kMetrics[kSOutsideFraction].name, "s_outside_fraction"));
static_assert(detail::same_name(kMetrics[kFailureTime].name, "failure_time"));
static_assert(detail::same_name(kMetrics[kWallTime].name, "wall_time"));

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
