// Per-(gain set, sample) rows of a tune sweep and the objectives of one gain set over its M
// samples (src/tune/README.md, "Objectives").
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "base/types.hpp"
#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "tune/tune_config.hpp"

namespace bipedmc {

/// What the sweep keeps of one (gain set, sample) simulation: the campaign metrics the
/// objectives need, stored as /metrics/<name> of the tune file.  NaN where a failed run has no
/// value (src/campaign/README.md, "Per-sample metrics").
struct TuneRow {
  std::int64_t status = -1;        ///< SimStatus, -1 = not computed
  Vec3 max_abs_e = Vec3::Zero();   ///< max_t |e_i| [m, m, rad]
  double mu_required = 0.0;        ///< max over the DSP and both feet of |F_x| / F_y [-]
  Vec6 peak_tau = Vec6::Zero();    ///< max_t |tau_j| [N m]
  Vec6 torque_tv = Vec6::Zero();   ///< total variation of tau_j on the output grid [N m]
  Vec3 nu_realized = Vec3::Zero(); ///< max over the DSP of the realized nu_i of (20) [-]
  Vec3 nu_design = Vec3::Zero();   ///< nu_i of (20) of the design [-]
  Vec3 alpha = Vec3::Zero(); ///< alpha the controller used ((21) when alpha_from_epsilon) [s/m, s/m, s/rad]
  Vec3 alpha_margin = Vec3::Zero(); ///< alpha_i / alpha_i,required [-]
  /// Every [requirements] entry met as `bipedmc campaign` evaluates it (meets(), with the gain
  /// set's controller): 1 met, 0 not, -1 the study states none (or pending).
  std::int64_t requirements_met = -1;
};

/// The row of a campaign sample's metrics.
TuneRow tune_row_of(const SampleMetrics& m);

/// Scalar tracking error of a row: max_i max_t |e_i| / scale_i [-] (+inf for a run that did not
/// complete the DSP: a failure counts as the worst value).
double tracking_error(const TuneRow& r, const Vec3& scale);

/// Objectives of one gain set over its M samples, every one minimised.
enum TuneObjective : int {
  kEWorst,             ///< max over samples of tracking_error [-]
  kEQ99,               ///< 99 % quantile (order statistic ceil(0.99 M)) of tracking_error [-]
  kMuWorst,            ///< max over samples of mu_required [-]
  kTauPeak,            ///< max over samples and actuators of peak |tau_j| [N m]
  kChattering,         ///< max over samples of sum_j torque_tv_j [N m]
  kNuWorst,            ///< max over samples and coordinates of the realized nu_i [-]
  kNuDesignWorst,      ///< max over samples and coordinates of the design nu_i of (20) [-]
  kLyapunovViolations, ///< samples with design_infeasible or some realized nu_i >= 1
  kFailures,           ///< samples whose status is not ok (contact_lost included)
  kNumTuneObjectives
};

/// "e_worst", "e_q99", "mu_worst", "tau_peak", "chattering", "nu_worst", "nu_design_worst",
/// "lyapunov_violations", "failures": the names of [tune] objective and pareto.
extern const std::array<const char*, kNumTuneObjectives> kTuneObjectiveNames;
/// Units of each objective.
extern const std::array<const char*, kNumTuneObjectives> kTuneObjectiveUnits;

/// Index of an objective name; std::invalid_argument for an unknown one.
TuneObjective tune_objective(const std::string& name);

using TuneObjectives = std::array<double, kNumTuneObjectives>;

/// Objectives of a gain set from its M rows (every row computed).  Failed runs count as +inf in
/// the worst-case and quantile objectives (nu_design_worst: a design_infeasible sample); nu_worst
/// takes the finite values only.
TuneObjectives compute_objectives(const std::vector<TuneRow>& rows, const Vec3& tracking_scale);

} // namespace bipedmc
