#include "control/sliding_mode_controller.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace bipedmc {

SlidingModeController::SlidingModeController(const BipedModel& estimate, const ControllerConfig& config)
    : estimate_(estimate), config_(config) {}

Vec5 pseudo_inverse_apply(const Mat35& C, const Vec3& v) {
  // C C^T is 3x3 symmetric positive definite when C has full row rank.
  const Mat3 CCt = C * C.transpose();
  return C.transpose() * CCt.llt().solve(v);
}

void SlidingModeController::compute(const ControllerInput& in, ControllerWorkspace& ws,
                                    ControllerOutput& out) const {
  const Vec3& L = config_.Lambda;
  // Tracking errors and the sliding variable (14): s = e_dot + 2 Lambda e + Lambda^2 int e.
  out.e = in.p - in.ref.p;
  out.e_dot = in.p_dot - in.ref.p_dot;
  const Vec3 L2 = L.cwiseProduct(L);
  out.s = out.e_dot + 2.0 * L.cwiseProduct(out.e) + L2.cwiseProduct(in.e_int);
  // (15) with K_d = 2 Lambda, K_p = Lambda^2, so that s_dot = p_ddot - u.
  out.u = in.ref.p_ddot - 2.0 * L.cwiseProduct(out.e_dot) - L2.cwiseProduct(out.e);

  // Estimated model at the measured state: B_hat, C_hat, H_hat.
  ReducedDynamics& m = ws.model_hat;
  evaluate_reduced_dynamics(estimate_, in.theta, in.theta_dot, m);

  // Equivalent control (16): T_hat = C_hat^- (u - B_hat p_dot) + H_hat.
  const Mat3 CCt = m.C * m.C.transpose();
  const Eigen::LLT<Mat3> CCt_llt(CCt);
  out.T_eq = m.C.transpose() * CCt_llt.solve(out.u - m.B * in.p_dot) + m.h;

  // Switching term of (17)/(18), consistent reading (src/control/README.md):
  //   T = T_hat - C_hat^- [ sw(alpha_j s_j) ((|C_hat| eta)_j + sigma_j) ]_j
  out.C_eta = m.C.cwiseAbs() * config_.eta;
  for (int j = 0; j < kNumCoords; ++j) {
    const double sw = config_.switching == Switching::kTanh
                          ? std::tanh(config_.alpha[j] * out.s[j])
                          : (out.s[j] > 0.0 ? 1.0 : (out.s[j] < 0.0 ? -1.0 : 0.0));
    out.k[j] = sw * (out.C_eta[j] + config_.sigma[j]);
  }
  out.T = out.T_eq - m.C.transpose() * CCt_llt.solve(out.k);
  out.T_null.setZero();
  if (config_.distribution != TorqueDistribution::kPseudoInverse) {
    // Same C_hat (T - H_hat), hence the same p_ddot of the estimated model, u - k; another
    // split of the load between the feet (src/control/README.md).
    const Vec5 T = distribute_torque(config_.distribution, config_.min_load_share, estimate_, m, in.theta,
                                     in.theta_dot, in.p_dot, out.u - out.k);
    out.T_null = T - out.T;
    out.T = T;
  }
}

} // namespace bipedmc
