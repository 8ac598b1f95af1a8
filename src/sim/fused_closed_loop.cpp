#include "sim/fused_closed_loop.hpp"

#include <cmath>

#include "control/torque_distribution.hpp"

namespace bipedmc {

namespace {

/// Cholesky factor D = L L^T of a symmetric positive definite N x N matrix, unrolled by the
/// compiler (N = 5: the inertia matrix (A1); N = 3: C_hat C_hat^T of (16)).  Solves, never
/// inverts: the reciprocal diagonal is kept only to multiply instead of divide.
template <int N> struct Cholesky {
  double L[N][N] = {};
  double inv_diag[N] = {};
  /// False when the matrix is not (numerically) positive definite.
  bool factor(const Eigen::Matrix<double, N, N>& A) {
    for (int j = 0; j < N; ++j) {
      double d = A(j, j);
      for (int k = 0; k < j; ++k)
        d -= L[j][k] * L[j][k];
      if (!(d > 0.0)) return false;
      const double ljj = std::sqrt(d);
      inv_diag[j] = 1.0 / ljj;
      L[j][j] = ljj;
      for (int i = j + 1; i < N; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k)
          v -= L[i][k] * L[j][k];
        L[i][j] = v * inv_diag[j];
      }
    }
    return true;
  }
  /// L^-1 b (forward substitution): with b-bar = L^-1 b, b^T A^-1 c = b-bar^T c-bar.
  Eigen::Matrix<double, N, 1> forward(const Eigen::Matrix<double, N, 1>& b) const {
    Eigen::Matrix<double, N, 1> y;
    for (int i = 0; i < N; ++i) {
      double v = b[i];
      for (int k = 0; k < i; ++k)
        v -= L[i][k] * y[k];
      y[i] = v * inv_diag[i];
    }
    return y;
  }
  /// L^-T y (back substitution).
  Eigen::Matrix<double, N, 1> backward(Eigen::Matrix<double, N, 1> y) const {
    for (int i = N - 1; i >= 0; --i) {
      double v = y[i];
      for (int k = i + 1; k < N; ++k)
        v -= L[k][i] * y[k];
      y[i] = v * inv_diag[i];
    }
    return y;
  }
  /// x = A^-1 b: forward substitution with L, back substitution with L^T.
  Eigen::Matrix<double, N, 1> solve(const Eigen::Matrix<double, N, 1>& b) const {
    Eigen::Matrix<double, N, 1> y = forward(b);
    for (int i = N - 1; i >= 0; --i) {
      double v = y[i];
      for (int k = i + 1; k < N; ++k)
        v -= L[k][i] * y[k];
      y[i] = v * inv_diag[i];
    }
    return y;
  }
};

/// A symmetric 2x2 system [a b; b d] y = r by Cramer's rule (S_c2 = J D^-1 J^T, SPD).
struct Sym2 {
  double a, b, d, inv_det;
  Sym2(double a_, double b_, double d_) : a(a_), b(b_), d(d_), inv_det(1.0 / (a_ * d_ - b_ * b_)) {}
  Vec2 solve(const Vec2& r) const {
    return Vec2((d * r[0] - b * r[1]) * inv_det, (a * r[1] - b * r[0]) * inv_det);
  }
};

/// [p q; r s] y = (u, v) by Cramer's rule.
inline Vec2 solve2(double p, double q, double r, double s, double u, double v) {
  const double inv_det = 1.0 / (p * s - q * r);
  return Vec2((s * u - q * v) * inv_det, (p * v - r * u) * inv_det);
}

/// sin and cos of the five link angles and of their pairwise differences.
struct Trig {
  Vec5 s, c;
  double cd[5][5]; ///< cos(theta_i - theta_j) = c_i c_j + s_i s_j
  double sd[5][5]; ///< sin(theta_i - theta_j) = s_i c_j - c_i s_j
  void differences() {
    for (int i = 0; i < kNumLinks; ++i) {
      cd[i][i] = 1.0;
      sd[i][i] = 0.0;
      for (int j = i + 1; j < kNumLinks; ++j) {
        cd[i][j] = cd[j][i] = c[i] * c[j] + s[i] * s[j];
        sd[i][j] = s[i] * c[j] - c[i] * s[j];
        sd[j][i] = -sd[i][j];
      }
    }
  }
};

/// theta_dot = W^-1 [v; 0] of (8) for the lengths l (a Side's), W = [R; J]: the hip rows of R
/// and the first two columns of J are the same 2x2 block A = [l1 c1, l2 c2; -l1 s1, -l2 s2], so
///   (th1_dot, th2_dot) = A^-1 v_12,  th3_dot = v_3,  (th4_dot, th5_dot) = -F^-1 v_12,
/// F = [l4 c4, l5 c5; -l4 s4, -l5 s5] (the front leg's block of J).
Vec5 joint_velocity_of(const Vec5& l, const Trig& tr, const Vec3& v) {
  Vec5 w;
  const Vec2 rear = solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], v[0], v[1]);
  const Vec2 front = solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], -v[0], -v[1]);
  w << rear[0], rear[1], v[2], front[0], front[1];
  return w;
}

/// W^-1 [a; b] of (9) with a general right-hand side: x_12 = A^-1 a_12, x_3 = a_3,
/// x_45 = F^-1 (b - A x_12).
Vec5 stacked_solve(const Vec5& l, const Trig& tr, const Vec3& a, const Vec2& b) {
  Vec5 x;
  const Vec2 rear = solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], a[0], a[1]);
  const double r0 = b[0] - (l[0] * tr.c[0] * rear[0] + l[1] * tr.c[1] * rear[1]);
  const double r1 = b[1] - (-l[0] * tr.s[0] * rear[0] - l[1] * tr.s[1] * rear[1]);
  const Vec2 front = solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], r0, r1);
  x << rear[0], rear[1], a[2], front[0], front[1];
  return x;
}

} // namespace

FusedClosedLoop::Side FusedClosedLoop::side_of(const BipedModel& model) {
  Side s;
  s.l = model.params.l;
  for (int i = 0; i < kNumLinks; ++i)
    s.al[i] = kChain[i] * s.l[i];
  s.P = model.P;
  s.gc = model.gc;
  s.mass = model.params.total_mass();
  s.g = model.params.g;
  return s;
}

FusedClosedLoop::FusedClosedLoop(const ClosedLoop& reference)
    : reference_(reference), covered_(covers(reference)), plant_(side_of(reference.plant())),
      hat_(side_of(reference.controller().estimate())), L_(reference.plant().params.L) {
  const ControllerConfig& c = reference.controller().config();
  Lambda_ = c.Lambda;
  Lambda2_ = c.Lambda.cwiseProduct(c.Lambda);
  alpha_ = c.alpha;
  sigma_ = c.sigma;
  eta_ = c.eta;
  switching_ = c.switching;
  distribution_ = c.distribution;
  min_load_share_ = c.min_load_share;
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
  if (!covered_) return false;
  for (double v : x) {
    if (!std::isfinite(v)) return false;
  }
  const Vec3 p(x[kStateP], x[kStateP + 1], x[kStateP + 2]);
  const Vec3 p_dot(x[kStatePdot], x[kStatePdot + 1], x[kStatePdot + 2]);
  const Vec3 e_int(x[kStateEint], x[kStateEint + 1], x[kStateEint + 2]);
  const Vec5& l = plant_.l;

  // --- Inverse kinematics, algebraic (fused_closed_loop.md, "Inverse kinematics"). --------
  // Rear leg: r = |hip|; the knee is a e + b n with e = hip / r, n = (e_y, -e_x) (e turned
  // towards +x), a = l1 cos(beta) = (l1^2 + r^2 - l2^2) / (2 r), b = l1 sin(beta) >= 0.
  Trig tr;
  const double xh = p[kHipX], yh = p[kHipY];
  const double r = std::sqrt(xh * xh + yh * yh);
  if (!(r < l[0] + l[1]) || !(r > std::abs(l[0] - l[1]))) return false;
  const double a_r = (l[0] * l[0] + r * r - l[1] * l[1]) / (2.0 * r);
  const double b_r = std::sqrt(std::max(0.0, l[0] * l[0] - a_r * a_r));
  const double knee_x = (a_r * xh + b_r * yh) / r, knee_y = (a_r * yh - b_r * xh) / r;
  tr.s[0] = knee_x / l[0];
  tr.c[0] = knee_y / l[0];
  tr.s[1] = (xh - knee_x) / l[1];
  tr.c[1] = (yh - knee_y) / l[1];
  // Front leg: v = foot - hip, q = |v|; the knee is hip + a' e - b' n with e = v / q,
  // a' = l4 cos(gamma) = (l4^2 + q^2 - l5^2) / (2 q), b' = l4 sin(gamma) >= 0.
  const double vx = L_ - xh, vy = -yh;
  const double q = std::sqrt(vx * vx + vy * vy);
  if (!(q < l[3] + l[4]) || !(q > std::abs(l[3] - l[4]))) return false;
  const double a_f = (l[3] * l[3] + q * q - l[4] * l[4]) / (2.0 * q);
  const double b_f = std::sqrt(std::max(0.0, l[3] * l[3] - a_f * a_f));
  const double kx = (a_f * vx - b_f * vy) / q, ky = (a_f * vy + b_f * vx) / q; // knee - hip
  tr.s[3] = kx / l[3];
  tr.c[3] = ky / l[3];
  tr.s[4] = (vx - kx) / l[4];
  tr.c[4] = (vy - ky) / l[4];
  // The torso: the only trigonometric call of the evaluation.
  tr.s[2] = std::sin(p[kTrunk]);
  tr.c[2] = std::cos(p[kTrunk]);
  tr.differences();
  // det [R; J] = l1 l2 sin(th1 - th2) l4 l5 sin(th4 - th5): a (nearly) straight knee is the
  // reference's to report (status singular).
  if (std::abs(tr.sd[0][1]) < kMinKneeSine || std::abs(tr.sd[3][4]) < kMinKneeSine) return false;

  // Joint rates of the plant (8) -- the measured theta_dot the controller also uses.
  const Vec5 w = joint_velocity_of(l, tr, p_dot);
  Vec5 w2;
  for (int i = 0; i < kNumLinks; ++i)
    w2[i] = w[i] * w[i];

  // D (A1) and H theta_dot + G (A2)-(A3) of a side at the shared angles.
  const auto inertia = [&tr](const Side& sd) {
    Mat5 D;
    for (int i = 0; i < kNumLinks; ++i)
      for (int j = 0; j < kNumLinks; ++j)
        D(i, j) = sd.P(i, j) * tr.cd[i][j];
    return D;
  };
  const auto bias = [&tr, &w2](const Side& sd) {
    Vec5 h;
    for (int i = 0; i < kNumLinks; ++i) {
      double acc = -sd.gc[i] * tr.s[i];
      for (int j = 0; j < kNumLinks; ++j)
        acc += sd.P(i, j) * tr.sd[i][j] * w2[j];
      h[i] = acc;
    }
    return h;
  };
  // Columns of J^T (6): (a_i l_i c_i) and (-a_i l_i s_i).
  const auto jacobian_rows = [&tr](const Side& sd, Vec5& jx, Vec5& jy) {
    for (int i = 0; i < kNumLinks; ++i) {
      jx[i] = sd.al[i] * tr.c[i];
      jy[i] = -sd.al[i] * tr.s[i];
    }
  };

  // --- Controller: the estimated model's C_hat and B_hat p_dot only (fused_closed_loop.md). --
  const Side& m = hat_;
  Cholesky<5> Dh;
  if (!Dh.factor(inertia(m))) return false;
  const Vec5 hh = bias(m);
  Vec5 jx, jy;
  jacobian_rows(m, jx, jy);
  // With D_hat = L L^T, the forward substitutions Ybar = L^-1 J_hat^T (5x2) and
  // Zbar = L^-1 R_hat^T (5x3; R_hat^T's trunk column is e_3) give every product of (11)
  // without the back substitutions: S_c2 = J D^-1 J^T = Ybar^T Ybar, S_c1 = R D^-1 J^T =
  // Zbar^T Ybar.  Then C_hat = R D^-1 - S_c1 S_c2^-1 J D^-1 of (13) is
  //   C_hat^T = L^-T (Zbar - Ybar K^T),  K = S_c1 S_c2^-1 (3x2),
  // three back substitutions.
  Vec5 rx = Vec5::Zero(), ry = Vec5::Zero(), e3 = Vec5::Zero();
  rx[0] = m.l[0] * tr.c[0];
  rx[1] = m.l[1] * tr.c[1];
  ry[0] = -m.l[0] * tr.s[0];
  ry[1] = -m.l[1] * tr.s[1];
  e3[2] = 1.0;
  const Vec5 Yx = Dh.forward(jx), Yy = Dh.forward(jy);
  const Vec5 Zx = Dh.forward(rx), Zy = Dh.forward(ry), Zt = Dh.forward(e3);
  const Sym2 Sc2(Yx.dot(Yx), Yx.dot(Yy), Yy.dot(Yy));
  Eigen::Matrix<double, 3, 2> Sc1;
  Sc1 << Zx.dot(Yx), Zx.dot(Yy), Zy.dot(Yx), Zy.dot(Yy), Zt.dot(Yx), Zt.dot(Yy);
  // K = S_c1 S_c2^-1, row by row (S_c2 symmetric).
  Eigen::Matrix<double, 3, 2> K;
  for (int i = 0; i < kNumCoords; ++i)
    K.row(i) = Sc2.solve(Sc1.row(i).transpose()).transpose();
  Mat35 C;
  C.row(0) = Dh.backward(Zx - K(0, 0) * Yx - K(0, 1) * Yy).transpose();
  C.row(1) = Dh.backward(Zy - K(1, 0) * Yx - K(1, 1) * Yy).transpose();
  C.row(2) = Dh.backward(Zt - K(2, 0) * Yx - K(2, 1) * Yy).transpose();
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
  const Vec3 Bp = Vec3(Rdot_wh[0], Rdot_wh[1], 0.0) - K * Jdot_wh;

  // Tracking errors, (14) and (15).
  const ReferencePoint ref = reference_.reference().at(t);
  const Vec3 e = p - ref.p;
  const Vec3 e_dot = p_dot - ref.p_dot;
  const Vec3 s = e_dot + 2.0 * Lambda_.cwiseProduct(e) + Lambda2_.cwiseProduct(e_int);
  const Vec3 u = ref.p_ddot - 2.0 * Lambda_.cwiseProduct(e_dot) - Lambda2_.cwiseProduct(e);
  // Switching term of (17)/(18): k_j = sw(alpha_j s_j) ((|C_hat| eta)_j + sigma_j).
  const Vec3 C_eta = C.cwiseAbs() * eta_;
  Vec3 k;
  for (int j = 0; j < kNumCoords; ++j) {
    const double sw = switching_ == Switching::kTanh ? std::tanh(alpha_[j] * s[j])
                                                     : (s[j] > 0.0 ? 1.0 : (s[j] < 0.0 ? -1.0 : 0.0));
    k[j] = sw * (C_eta[j] + sigma_[j]);
  }
  Vec5 T;
  if (distribution_ == TorqueDistribution::kPseudoInverse) {
    // (16)-(18): T = H_hat + C_hat^T (C_hat C_hat^T)^-1 (u - B_hat p_dot - k).
    Cholesky<3> G;
    if (!G.factor(C * C.transpose())) return false;
    T = hh + C.transpose() * G.solve(u - Bp - k);
  } else {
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
    const double scale = 1.0 / (m.mass * m.g);
    Vec2 a_com(0.0, 0.0);
    for (int i = 0; i < kNumLinks; ++i) {
      a_com[0] += scale * m.gc[i] * (tr.c[i] * th_dd[i] - tr.s[i] * w2[i]);
      a_com[1] += scale * m.gc[i] * (-tr.s[i] * th_dd[i] - tr.c[i] * w2[i]);
    }
    const Vec2 F = m.mass * (a_com + Vec2(0.0, m.g));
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

  // --- Plant: p_ddot through the Schur complement of the constraint (fused_closed_loop.md). -
  //   z = D^-1 (T - H),  lambda = -S_c2^-1 (Jdot theta_dot + J z),  theta_ddot = z + D^-1 J^T lambda,
  //   p_ddot = R theta_ddot + Rdot theta_dot.
  const Side& pl = plant_;
  Cholesky<5> D;
  if (!D.factor(inertia(pl))) return false;
  const Vec5 h = bias(pl);
  Vec5 Jx, Jy;
  jacobian_rows(pl, Jx, Jy);
  // With D = L L^T and the forward substitutions Pbar = L^-1 J^T, zbar = L^-1 (T - H):
  // S_c2 = Pbar^T Pbar, J z = Pbar^T zbar, and theta_ddot = L^-T (zbar + Pbar lambda).
  const Vec5 Px = D.forward(Jx), Py = D.forward(Jy), zb = D.forward(T - h);
  const Sym2 S(Px.dot(Px), Px.dot(Py), Py.dot(Py));
  double jdx = 0.0, jdy = 0.0; // Jdot theta_dot of (7)
  for (int i = 0; i < kNumLinks; ++i) {
    jdx -= pl.al[i] * tr.s[i] * w2[i];
    jdy -= pl.al[i] * tr.c[i] * w2[i];
  }
  const Vec2 lambda = -S.solve(Vec2(jdx + Px.dot(zb), jdy + Py.dot(zb)));
  const Vec5 th_dd = D.backward(zb + lambda[0] * Px + lambda[1] * Py);
  Vec3 p_ddot;
  p_ddot[0] = l[0] * tr.c[0] * th_dd[0] + l[1] * tr.c[1] * th_dd[1] -
              (l[0] * tr.s[0] * w2[0] + l[1] * tr.s[1] * w2[1]);
  p_ddot[1] = -l[0] * tr.s[0] * th_dd[0] - l[1] * tr.s[1] * th_dd[1] -
              (l[0] * tr.c[0] * w2[0] + l[1] * tr.c[1] * w2[1]);
  p_ddot[2] = th_dd[2];
  if (!p_ddot.allFinite()) return false;

  for (int i = 0; i < kNumCoords; ++i) {
    dxdt[kStateP + i] = p_dot[i];
    dxdt[kStatePdot + i] = p_ddot[i];
    dxdt[kStateEint + i] = e[i];
  }
  return true;
}

} // namespace bipedmc
