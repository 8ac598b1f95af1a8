#include "campaign/sample_metrics.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace bipedmc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
} // namespace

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
