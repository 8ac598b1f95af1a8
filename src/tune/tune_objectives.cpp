#include "tune/tune_objectives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "campaign/status_counts.hpp"
#include "sim/simulation_result.hpp"
#include "tune/tune_config.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

static_assert(kTuneObjectiveKeys.size() == static_cast<std::size_t>(kNumTuneObjectives),
              "one [tune] objective name per TuneObjective");
const std::array<const char*, kNumTuneObjectives> kTuneObjectiveNames = kTuneObjectiveKeys;
const std::array<const char*, kNumTuneObjectives> kTuneObjectiveUnits = {"1", "1", "1",       "N m",    "N m",
                                                                         "1", "1", "samples", "samples"};

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// NaN (no value: a failed run) becomes +inf, the worst value.
double worst_if_nan(double x) {
  return std::isnan(x) ? kInf : x;
}

/// Largest entry, +inf when any is NaN.
template <int N> double worst_entry(const Eigen::Matrix<double, N, 1>& v) {
  double m = -kInf;
  for (int k = 0; k < N; ++k)
    m = std::max(m, worst_if_nan(v[k]));
  return m;
}

} // namespace

TuneRow tune_row_of(const SampleMetrics& m) {
  TuneRow r;
  r.status = static_cast<std::int64_t>(m.status);
  for (int i = 0; i < kNumCoords; ++i) {
    r.max_abs_e[i] = m.at(kMaxAbsE, i);
    r.nu_realized[i] = m.at(kNuRealized, i);
    r.nu_design[i] = m.at(kNuDesign, i);
    r.alpha[i] = m.at(kAlpha, i);
    r.alpha_margin[i] = m.at(kAlphaMargin, i);
  }
  r.mu_required = m.at(kMuRequired);
  for (int j = 0; j < kNumActuators; ++j) {
    r.peak_tau[j] = m.at(kPeakTau, j);
    r.torque_tv[j] = m.at(kTorqueTv, j);
  }
  // A closed-loop failure's values are censored (known only up to the failure, or not at all):
  // NaN, which every objective counts as the worst value (worst_if_nan), so that a slip or a
  // lost contact is never a good sample.
  if (is_closed_loop_failure(m.status)) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    r.max_abs_e.setConstant(kNaN);
    r.nu_realized.setConstant(kNaN);
    r.alpha_margin.setConstant(kNaN);
    r.mu_required = kNaN;
    r.peak_tau.setConstant(kNaN);
    r.torque_tv.setConstant(kNaN);
  }
  return r;
}

double tracking_error(const TuneRow& r, const Vec3& scale) {
  double e = 0.0;
  for (int i = 0; i < kNumCoords; ++i)
    e = std::max(e, worst_if_nan(r.max_abs_e[i] / scale[i]));
  return e;
}

TuneObjective tune_objective(const std::string& name) {
  for (int k = 0; k < kNumTuneObjectives; ++k) {
    if (name == kTuneObjectiveNames[static_cast<size_t>(k)]) return static_cast<TuneObjective>(k);
  }
  throw std::invalid_argument("unknown tune objective '" + name + "'");
}

TuneObjectives compute_objectives(const std::vector<TuneRow>& rows, const Vec3& tracking_scale) {
  if (rows.empty()) throw std::invalid_argument("compute_objectives: no samples");
  TuneObjectives o{};
  o[kNuWorst] = -kInf;
  std::vector<double> e(rows.size());
  for (size_t j = 0; j < rows.size(); ++j) {
    const TuneRow& r = rows[j];
    e[j] = tracking_error(r, tracking_scale);
    o[kMuWorst] = std::max(o[kMuWorst], worst_if_nan(r.mu_required));
    o[kTauPeak] = std::max(o[kTauPeak], worst_entry(r.peak_tau));
    o[kChattering] = std::max(o[kChattering], worst_if_nan(r.torque_tv.sum()) /* NaN sum: a failed run */);
    const std::optional<SimStatus> status = status_of(r.status);
    const bool infeasible = status && is_design_failure(*status);
    o[kNuDesignWorst] = std::max(o[kNuDesignWorst], infeasible ? kInf : worst_entry(r.nu_design));
    // A failure of the design or of the closed loop is a sample where (20)-(21) did not hold, as
    // the report counts it (src/campaign/README.md, "Failures").
    bool violated = infeasible || (status && is_closed_loop_failure(*status));
    for (int i = 0; i < kNumCoords; ++i) {
      const double nu = r.nu_realized[i];
      if (std::isfinite(nu)) o[kNuWorst] = std::max(o[kNuWorst], nu);
      violated = violated || nu >= 1.0; // NaN compares false: a run without the DSP is a failure
    }
    o[kLyapunovViolations] += violated ? 1.0 : 0.0;
    o[kFailures] += r.status != static_cast<std::int64_t>(SimStatus::kOk) ? 1.0 : 0.0;
  }
  const std::vector<double> sorted = stats::sorted_finite_or_inf(e);
  o[kEWorst] = sorted.back();
  o[kEQ99] = stats::quantile(sorted, 0.99);
  if (o[kNuWorst] == -kInf) o[kNuWorst] = kInf; // no sample completed the DSP
  return o;
}

} // namespace bipedmc
