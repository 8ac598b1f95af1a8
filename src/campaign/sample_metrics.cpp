#include "campaign/sample_metrics.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace bipedmc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr std::array<MetricInfo, kNumMetrics> make_table() {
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
} // namespace

const std::array<MetricInfo, kNumMetrics> kMetrics = make_table();

double chatter_frequency(const Eigen::VectorXd& t, const Eigen::Ref<const Eigen::VectorXd>& x) {
  const Eigen::Index n = x.size();
  if (n < 3 || !(t[n - 1] > t[0])) return 0.0;
  // Increments below the rounding level of the signal carry no direction.
  const double floor = 1e-12 * std::max(1.0, x.cwiseAbs().maxCoeff());
  int last = 0; // sign of the last increment above the floor
  long reversals = 0;
  for (Eigen::Index k = 1; k < n; ++k) {
    const double d = x[k] - x[k - 1];
    const int sign = d > floor ? 1 : (d < -floor ? -1 : 0);
    if (sign == 0) continue;
    reversals += last != 0 && sign != last ? 1 : 0;
    last = sign;
  }
  return static_cast<double>(reversals) / (2.0 * (t[n - 1] - t[0]));
}

double limit_active_fraction(const Eigen::Ref<const Eigen::VectorXd>& x, double limit) {
  if (!(limit > 0.0) || x.size() == 0) return 0.0;
  long active = 0;
  for (Eigen::Index k = 0; k < x.size(); ++k)
    active += std::abs(x[k]) >= (1.0 - 1e-12) * limit ? 1 : 0;
  return static_cast<double>(active) / static_cast<double>(x.size());
}

void compute_metrics(const SimulationResult& r, SampleMetrics& out) {
  out.status = r.status;
  out.values.fill(kNaN);
  out.at(kSteps) = static_cast<double>(r.steps);
  out.at(kRhsEvaluations) = static_cast<double>(r.rhs_evaluations);
  out.at(kWallTime) = r.wall_time;
  for (int i = 0; i < kNumCoords; ++i) {
    out.at(kAlpha, i) = r.controller.alpha[i];
    out.at(kNuDesign, i) = r.nu[i];
  }
  if (r.status != SimStatus::kOk) {
    out.at(kFailureTime) = r.failure_row >= 0 && r.failure_row < r.t.size() ? r.t[r.failure_row]
                           : r.t.size() > 0                                 ? r.t[r.t.size() - 1]
                                                                            : 0.0;
  }
  // The rows the run recorded: the whole DSP (ok), or the rows up to the one showing a slip or a
  // lost contact (censored values: what happened until the failure), or with the contact held.
  const bool has_rows = r.status == SimStatus::kOk || is_contact_failure(r.status);
  if (!has_rows || r.t.size() == 0) return;
  const Eigen::Index n = r.t.size();
  const ControllerConfig& c = r.controller;
  for (int i = 0; i < kNumCoords; ++i) {
    out.at(kMaxAbsE, i) = r.e.col(i).cwiseAbs().maxCoeff();
    out.at(kRmsE, i) = std::sqrt(r.e.col(i).squaredNorm() / static_cast<double>(n));
    out.at(kMaxAbsEDot, i) = (r.p_dot.col(i) - r.p_dot_ref.col(i)).cwiseAbs().maxCoeff();
    out.at(kKMinRealized, i) = r.K_diag.col(i).minCoeff();

    // Realized nu of (20): what tanh(alpha_i |s_i|) had to exceed along this trajectory for
    // s_i s_i_dot < 0 whatever the other rows' switching terms do (src/control/README.md).
    double nu = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double K = r.K_diag(k, i);
      const double push = std::abs(r.C_delta_D(k, i)) + r.K_coupling(k, i);
      nu = std::max(nu, K > 0.0 ? push / (K * r.switching_gain(k, i)) : kInf);
    }
    out.at(kNuRealized, i) = nu;
    const double eps = c.epsilon[i];
    const double alpha_req = nu < 1.0 ? std::atanh(nu) / eps : kInf;
    out.at(kAlphaRequired, i) = alpha_req;
    out.at(kAlphaMargin, i) = alpha_req > 0.0 ? c.alpha[i] / alpha_req : kInf;

    // Boundary layer: after the first entry, how often was |s_i| > eps_i?
    Eigen::Index entry = 0;
    while (entry < n && std::abs(r.s(entry, i)) > eps)
      ++entry;
    long outside = 0;
    for (Eigen::Index k = entry; k < n; ++k)
      outside += std::abs(r.s(k, i)) > eps ? 1 : 0;
    out.at(kSOutsideFraction, i) =
        entry < n ? static_cast<double>(outside) / static_cast<double>(n - entry) : 1.0;
  }
  out.at(kMuRequired) = r.mu_required.maxCoeff();
  out.at(kMuComBound) = r.mu_com_bound.maxCoeff();
  out.at(kMinNormalForce, 0) = r.grf_rear.col(1).minCoeff();
  out.at(kMinNormalForce, 1) = r.grf_front.col(1).minCoeff();
  for (int j = 0; j < kNumActuators; ++j) {
    out.at(kPeakTau, j) = r.tau.col(j).cwiseAbs().maxCoeff();
    out.at(kTorqueTv, j) =
        n > 1 ? (r.tau.col(j).tail(n - 1) - r.tau.col(j).head(n - 1)).cwiseAbs().sum() : 0.0;
    out.at(kChatterFrequency, j) = chatter_frequency(r.t, r.tau.col(j));
    out.at(kTorqueLimitActive, j) = limit_active_fraction(r.tau.col(j), r.torque_limit[j]);
  }
  for (int k = 0; k < kNumLinks; ++k) {
    const double eta = c.eta[k];
    const double dmax = r.delta_D.col(k).cwiseAbs().maxCoeff();
    out.at(kDeltaDRatio, k) = eta > 0.0 ? dmax / eta : (dmax > 0.0 ? kInf : 0.0);
  }
}

std::vector<std::string> column_names(const char* column_set) {
  const std::string set = column_set;
  if (set == "coords") return {kCoordNames.begin(), kCoordNames.end()};
  if (set == "actuators") return {kActuatorNames.begin(), kActuatorNames.end()};
  if (set == "links") return {kLinkNames.begin(), kLinkNames.end()};
  if (set == "feet") return {"rear", "front"};
  return {};
}

} // namespace bipedmc
