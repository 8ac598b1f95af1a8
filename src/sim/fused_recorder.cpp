#include "sim/fused_recorder.hpp"

#include "model/actuation.hpp"

namespace bipedmc {

using fused::Cholesky;

void FusedRecorder::operator()(const State& x, double t, int row) {
  RowValues v;
  if (fused_row(x, t, v)) {
    reference_.store(v, t, row);
  } else {
    reference_(x, t, row);
  }
}

bool FusedRecorder::fused_row(const State& x, double t, RowValues& v) const {
  FusedPoint pt;
  const ActuatorSegment* hold = ws_ != nullptr ? ws_->hold : nullptr;
  if (hold != nullptr ? !fused_.fused_point_held(x, t, *hold, pt) : !fused_.fused_point(x, t, pt))
    return false;
  const fused::Trig& tr = pt.tr;
  const fused::ModelSide& pl = fused_.plant_side();
  v.p = Vec3(x[kStateP], x[kStateP + 1], x[kStateP + 2]);
  v.p_dot = Vec3(x[kStatePdot], x[kStatePdot + 1], x[kStatePdot + 2]);
  v.theta = fused::link_angles(tr, fused_.reference().plant().params.L, v.p);
  v.theta_dot = pt.w;
  v.theta_ddot = pt.theta_ddot;
  // The actuators' torque: the law's in the ideal loop, the held (saturated, lagged) output
  // under sampled-data control.
  v.T = hold != nullptr ? pt.T_act : pt.T;
  v.tau = hold != nullptr ? pt.tau_act : actuator_from_generalized(pt.T);
  v.p_ref = pt.ref.p;
  v.p_dot_ref = pt.ref.p_dot;
  v.e = pt.e;
  v.s = pt.s;
  // The front foot's force is the multiplier of (12); the rear foot's from the whole-body
  // momentum balance F_rear + lambda + M g_vec = M a_com, a_com of the plant's link centres
  // (model/contact.hpp, com_acceleration, from the shared sines and cosines).
  v.lambda = pt.lambda;
  double a_com[2];
  fused::com_acceleration(pl, tr, pt.theta_ddot, pt.w2, a_com);
  v.rear = pl.mass * (Vec2(a_com[0], a_com[1]) + Vec2(0.0, pl.g)) - pt.lambda;

  // Lyapunov diagnostics (as BipedRecorder): T* = C^-(u - B p_dot) + H with the true model,
  // Delta_D = T_eq + T_null - T* = T + C_hat^- k - T* (T_null = T - (T_eq - C_hat^- k), zero
  // for the pseudo-inverse), K = C C_hat^-, C^- = C^T (C C^T)^-1.  The plant's C and
  // K_c = S_c1 S_c2^-1 complete its factorisation (fused::InputMatrix::finish); its B p_dot is
  // Rdot theta_dot - K_c Jdot theta_dot (theta_dot = W^-1 [p_dot; 0] with its own lengths).
  fused::InputMatrix& plant = pt.plant;
  plant.finish(pl, tr);
  const Mat35& C = plant.C;
  const Mat35& C_hat = pt.hat.C;
  Vec2 Rdot_w(0.0, 0.0);
  for (int i = 0; i < 2; ++i) {
    Rdot_w[0] -= pl.l[i] * tr.s[i] * pt.w2[i];
    Rdot_w[1] -= pl.l[i] * tr.c[i] * pt.w2[i];
  }
  const Vec3 B_p_dot = Vec3(Rdot_w[0], Rdot_w[1], 0.0) - plant.K * pt.J_dot_w;
  // C_hat C_hat^T's factor: the pseudo-inverse's own (fused_point), else factored here.
  Cholesky<3> CCt, CCt_own;
  if (!pt.G_hat_factored && !CCt_own.factor(C_hat * C_hat.transpose())) return false;
  const Cholesky<3>& CCt_hat = pt.G_hat_factored ? pt.G_hat : CCt_own;
  if (!CCt.factor(C * C.transpose())) return false;
  const Vec5 T_star = C.transpose() * CCt.solve(pt.u - B_p_dot) + pt.h;
  v.delta_D = pt.T + C_hat.transpose() * CCt_hat.solve(pt.k) - T_star;
  // K^T = (C_hat C_hat^T)^-1 C_hat C^T, column by column.
  for (int j = 0; j < kNumCoords; ++j)
    v.K.row(j) = CCt_hat.solve(C_hat * C.row(j).transpose()).transpose();
  v.C_delta_D = C * v.delta_D;
  v.switching_gain = pt.C_eta + fused_.reference().controller().config().sigma;
  return v.theta.allFinite() && v.rear.allFinite() && v.delta_D.allFinite() && v.C_delta_D.allFinite() &&
         v.K.allFinite() && v.switching_gain.allFinite() && v.tau.allFinite();
}

} // namespace bipedmc
