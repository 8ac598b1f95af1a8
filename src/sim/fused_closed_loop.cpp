#include "sim/fused_closed_loop.hpp"

#include <cmath>

#include "control/torque_distribution.hpp"
#include "model/actuation.hpp"
#include "sim/lanes.hpp"

namespace bipedmc {

using fused::Cholesky;
using fused::joint_velocity_of;
using fused::stacked_solve;
using fused::Sym2;
using fused::Trig;

FusedClosedLoop::FusedClosedLoop(const ClosedLoop& reference)
    : reference_(reference), covered_(covers(reference)), plant_(fused::side_of(reference.plant())),
      hat_(fused::side_of(reference.controller().estimate())), L_(reference.plant().params.L) {
  const ControllerConfig& c = reference.controller().config();
  Lambda_ = c.Lambda;
  Lambda2_ = c.Lambda.cwiseProduct(c.Lambda);
  alpha_ = c.alpha;
  sigma_ = c.sigma;
  eta_ = c.eta;
  switching_ = c.switching;
  distribution_ = c.distribution;
  min_load_share_ = c.min_load_share;
  const ImplementationConfig* impl = reference.implementation();
  friction_ = impl != nullptr && impl->joint_friction() ? impl : nullptr;
}

bool FusedClosedLoop::covers(const ClosedLoop& loop) {
  const ImplementationConfig* impl = loop.implementation();
  return impl == nullptr || (!impl->sampled() && !impl->limited() && !impl->joint_friction());
}

void FusedClosedLoop::rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const {
  if (ws.hold == nullptr && fused_rhs(x, dxdt, t)) return;
  reference_.rhs(x, dxdt, t, ws);
}

bool FusedClosedLoop::fused_rhs(const State& x, State& dxdt, double t) const {
  FusedPoint pt;
  if (!fused_point(x, t, pt)) return false;
  for (int i = 0; i < kNumCoords; ++i) {
    dxdt[kStateP + i] = x[kStatePdot + i];
    dxdt[kStatePdot + i] = pt.p_ddot[i];
    dxdt[kStateEint + i] = pt.e[i];
  }
  return true;
}

bool FusedClosedLoop::fused_point(const State& x, double t, FusedPoint& pt) const {
  return covered_ && point(x, t, nullptr, pt);
}

bool FusedClosedLoop::fused_point_held(const State& x, double t, const ActuatorSegment& hold,
                                       FusedPoint& pt) const {
  return point(x, t, &hold, pt);
}

bool FusedClosedLoop::law(const Trig& tr, const Vec5& w, const Vec5& w2, const Vec3& p, const Vec3& p_dot,
                          const Vec3& e_int, double t, FusedPoint& pt) const {
  // D (A1) (fused::inertia) and H theta_dot + G (A2)-(A3) (fused::bias) of a side at the
  // shared angles.
  const auto bias = [&tr, &w2](const Side& sd) { return fused::bias(sd, tr, w2); };

  // --- Controller: the estimated model's C_hat and B_hat p_dot only (fused_closed_loop.md). --
  // C_hat = R D^-1 - S_c1 S_c2^-1 J D^-1 of (13) through the Cholesky factor D_hat = L L^T
  // and the forward substitutions Ybar = L^-1 J_hat^T, Zbar = L^-1 R_hat^T (fused::InputMatrix);
  // K = S_c1 S_c2^-1 (3x2).
  const Side& m = hat_;
  fused::InputMatrix& in = pt.hat;
  if (!in.compute(m, tr)) return false;
  const Vec5& hh = pt.h_hat = bias(m);
  const Cholesky<5>& Dh = in.D;
  const Vec5 &Yx = in.Yx, &Yy = in.Yy;
  const Sym2& Sc2 = in.Sc2;
  const Eigen::Matrix<double, 3, 2>& K = in.K;
  const Mat35& C = in.C;
  // B_hat p_dot = Rdot_hat W_hat^-1 [p_dot; 0] - K Jdot_hat W_hat^-1 [p_dot; 0], the dotted
  // Jacobians (5), (7) at the measured theta_dot, W_hat^-1 of the estimate's lengths.
  const Vec5 wh = joint_velocity_of(m.l, tr, p_dot);
  Vec2 Rdot_wh(0.0, 0.0), Jdot_wh(0.0, 0.0);
  for (int i = 0; i < 2; ++i) {
    Rdot_wh[0] -= m.l[i] * tr.s[i] * w[i] * wh[i];
    Rdot_wh[1] -= m.l[i] * tr.c[i] * w[i] * wh[i];
  }
  for (int i = 0; i < kNumLinks; ++i) {
    Jdot_wh[0] -= m.al[i] * tr.s[i] * w[i] * wh[i];
    Jdot_wh[1] -= m.al[i] * tr.c[i] * w[i] * wh[i];
  }
  const Vec3& Bp = pt.B_p_dot_hat = Vec3(Rdot_wh[0], Rdot_wh[1], 0.0) - K * Jdot_wh;

  // Tracking errors, (14) and (15).
  const ReferencePoint& ref = pt.ref = reference_.reference().at(t);
  const Vec3& e = pt.e = p - ref.p;
  const Vec3 e_dot = p_dot - ref.p_dot;
  const Vec3& s = pt.s = e_dot + 2.0 * Lambda_.cwiseProduct(e) + Lambda2_.cwiseProduct(e_int);
  const Vec3& u = pt.u = ref.p_ddot - 2.0 * Lambda_.cwiseProduct(e_dot) - Lambda2_.cwiseProduct(e);
  // Switching term of (17)/(18): k_j = sw(alpha_j s_j) ((|C_hat| eta)_j + sigma_j).
  const Vec3& C_eta = pt.C_eta = C.cwiseAbs() * eta_;
  Vec3& k = pt.k;
  for (int j = 0; j < kNumCoords; ++j) {
    const double sw = switching_ == Switching::kTanh ? lanes::tanh(alpha_[j] * s[j])
                                                     : (s[j] > 0.0 ? 1.0 : (s[j] < 0.0 ? -1.0 : 0.0));
    k[j] = sw * (C_eta[j] + sigma_[j]);
  }
  Vec5& T = pt.T;
  if (distribution_ == TorqueDistribution::kPseudoInverse) {
    // (16)-(18): T = H_hat + C_hat^T (C_hat C_hat^T)^-1 (u - B_hat p_dot - k).
    Cholesky<3>& G = pt.G_hat;
    if (!(pt.G_hat_factored = G.factor(C * C.transpose()))) return false;
    T = hh + C.transpose() * G.solve(u - Bp - k);
  } else {
    pt.G_hat_factored = false;
    // The same motion u - k of the estimated model split by the distribution: the total
    // ground force F = M (a_com - g_vec) at theta_ddot_hat = W_hat^-1 ([u - k - Rdot theta_dot;
    // -Jdot theta_dot]) and the front force map lambda = lambda_0 - G T of (12b).
    const Vec3 p_cmd = u - k;
    Vec2 Rdot_w(0.0, 0.0), Jdot_w(0.0, 0.0);
    for (int i = 0; i < 2; ++i) {
      Rdot_w[0] -= m.l[i] * tr.s[i] * w2[i];
      Rdot_w[1] -= m.l[i] * tr.c[i] * w2[i];
    }
    for (int i = 0; i < kNumLinks; ++i) {
      Jdot_w[0] -= m.al[i] * tr.s[i] * w2[i];
      Jdot_w[1] -= m.al[i] * tr.c[i] * w2[i];
    }
    const Vec5 th_dd =
        stacked_solve(m.l, tr, Vec3(p_cmd[0] - Rdot_w[0], p_cmd[1] - Rdot_w[1], p_cmd[2]), -Jdot_w);
    double a_com[2];
    fused::com_acceleration(m, tr, th_dd, w2, a_com);
    const Vec2 F = m.mass * (Vec2(a_com[0], a_com[1]) + Vec2(0.0, m.g));
    // G = S_c2^-1 J D^-1 (its rows: back substitutions of Ybar's columns), and
    // J D^-1 H = Ybar^T (L^-1 H).
    const Vec5 Gx = Dh.backward(Yx), Gy = Dh.backward(Yy), hbar = Dh.forward(hh);
    FrontForceMap front;
    for (int i = 0; i < kNumLinks; ++i)
      front.G.col(i) = Sc2.solve(Vec2(Gx[i], Gy[i]));
    front.lambda_0 = -Sc2.solve(Jdot_wh - Vec2(Yx.dot(hbar), Yy.dot(hbar)));
    T = distribute_torque(distribution_, min_load_share_, C, hh, Bp, p_cmd, F, front);
  }
  if (!T.allFinite()) return false;
  return true;
}

bool FusedClosedLoop::fused_configuration(const State& x, FusedPoint& pt) const {
  for (double v : x) {
    if (!std::isfinite(v)) return false;
  }
  const Vec3 p(x[kStateP], x[kStateP + 1], x[kStateP + 2]);
  const Vec3 p_dot(x[kStatePdot], x[kStatePdot + 1], x[kStatePdot + 2]);
  if (!fused::algebraic_ik(plant_.l, L_, p, pt.tr)) return false;
  pt.w = joint_velocity_of(plant_.l, pt.tr, p_dot);
  for (int i = 0; i < kNumLinks; ++i)
    pt.w2[i] = pt.w[i] * pt.w[i];
  return true;
}

bool FusedClosedLoop::fused_law_at(const Vec5& theta, const Vec5& theta_dot, const Vec3& p, const Vec3& p_dot,
                                   const Vec3& e_int, double t, FusedPoint& pt) const {
  if (!theta.allFinite() || !theta_dot.allFinite() || !p.allFinite() || !p_dot.allFinite() ||
      !e_int.allFinite())
    return false;
  // The five sincos of the measured angles (SLEEF's, as the torso's of the inverse kinematics)
  // and their differences (section 1); theta_dot as measured.
  Trig& tr = pt.tr;
  for (int i = 0; i < kNumLinks; ++i)
    lanes::sincos(theta[i], tr.s[i], tr.c[i]);
  tr.differences();
  pt.w = theta_dot;
  for (int i = 0; i < kNumLinks; ++i)
    pt.w2[i] = theta_dot[i] * theta_dot[i];
  return law(tr, pt.w, pt.w2, p, p_dot, e_int, t, pt);
}

bool FusedClosedLoop::point(const State& x, double t, const ActuatorSegment* hold, FusedPoint& pt) const {
  for (double v : x) {
    if (!std::isfinite(v)) return false;
  }
  const Vec3 p(x[kStateP], x[kStateP + 1], x[kStateP + 2]);
  const Vec3 p_dot(x[kStatePdot], x[kStatePdot + 1], x[kStatePdot + 2]);
  const Vec3 e_int(x[kStateEint], x[kStateEint + 1], x[kStateEint + 2]);
  const Vec5& l = plant_.l;

  // --- Inverse kinematics, algebraic (fused_closed_loop.md, "Inverse kinematics"): the
  // reference's reachability and straight-knee tests (margin 0); a rejected state is the
  // reference's to report (statuses unreachable, singular).
  Trig& tr = pt.tr;
  if (!fused::algebraic_ik(l, L_, p, tr)) return false;

  // Joint rates of the plant (8) -- the measured theta_dot the controller also uses.
  const Vec5& w = pt.w = joint_velocity_of(l, tr, p_dot);
  Vec5& w2 = pt.w2;
  for (int i = 0; i < kNumLinks; ++i)
    w2[i] = w[i] * w[i];

  // --- Controller (14)-(18) at the plant's angles and rates (the controller measures them).
  if (!law(tr, w, w2, p, p_dot, e_int, t, pt)) return false;
  const Vec5& T = pt.T;

  // The torque on the plant: the law's T, or under sampled-data control the actuators' output
  // (the held command through the lag and the rate limit, sim/actuator.hpp) as T_act = A^T tau
  // plus the joint friction T_f = A^T (-b q_dot - F_c tanh(q_dot / w)), q_dot = A theta_dot
  // (src/sim/implementation.md).
  pt.T_plant = T;
  if (hold != nullptr) {
    pt.tau_act = hold->output(t);
    pt.T_plant = pt.T_act = generalized_from_actuator(pt.tau_act);
    if (friction_ != nullptr) pt.T_plant += joint_friction_torque(*friction_, w);
    if (!pt.T_plant.allFinite()) return false;
  }

  // --- Plant: p_ddot through the Schur complement of the constraint (fused_closed_loop.md,
  // section 3; fused::constrained_acceleration).
  return fused::constrained_acceleration(plant_, tr, w2, pt.T_plant, pt.plant, pt.h, pt.J_dot_w, pt.lambda,
                                         pt.theta_ddot, pt.p_ddot);
}

} // namespace bipedmc
