// The fused model's pieces shared by the closed loop's right-hand side (FusedClosedLoop,
// sim/fused_closed_loop.hpp) and the design along the reference (max_nu_along_reference_fused):
// sines and cosines of the link angles from the algebraic inverse kinematics, and the reduced
// model's input matrix C of (13) from them through one Cholesky factorisation of D.  The maths
// is in src/sim/fused_closed_loop.md; the functions are inline (the right-hand side's hot path).
#pragma once

#include <cmath>

#include "control/controller_config.hpp"
#include "control/lyapunov_design.hpp"
#include "model/biped_model.hpp"
#include "model/kinematics.hpp"
#include "reference/dsp_reference.hpp"
#include "sim/lanes.hpp"

namespace bipedmc {
namespace fused {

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
    return backward(forward(b));
  }
};

/// A symmetric 2x2 system [a b; b d] y = r by Cramer's rule (S_c2 = J D^-1 J^T, SPD).
struct Sym2 {
  double a = 0.0, b = 0.0, d = 0.0, inv_det = 0.0;
  Sym2() = default;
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

/// One model's constants: the plant (true parameters) or the controller's estimate.
struct ModelSide {
  Vec5 l;            ///< link lengths [m]
  Vec5 al;           ///< a_i l_i: the constraint Jacobian's lengths (a_3 = 0) [m]
  Mat5 P;            ///< p_ij of (A1)-(A2) [kg m^2]
  Vec5 gc;           ///< g_i of (A3) [N m]
  double mass = 0.0; ///< total mass [kg]
  double g = 9.81;   ///< [m/s^2]
};

inline ModelSide side_of(const BipedModel& model) {
  ModelSide s;
  s.l = model.params.l;
  for (int i = 0; i < kNumLinks; ++i)
    s.al[i] = kChain[i] * s.l[i];
  s.P = model.P;
  s.gc = model.gc;
  s.mass = model.params.total_mass();
  s.g = model.params.g;
  return s;
}

/// The inverse kinematics in closed algebraic form (fused_closed_loop.md, "Inverse
/// kinematics"): the sines and cosines of the link angles of the configuration p = (x_h, y_h,
/// theta_3) for the lengths l and the step length L, and their differences.  False where the
/// reference inverse_kinematics (model/kinematics.hpp) must decide: a leg out of reach or a
/// (nearly) straight knee.  `margin` >= 0 widens every rejection band by that relative amount
/// (reach below (1 - margin)(l_a + l_b) and above (1 + margin)|l_a - l_b|, knee sine at least
/// (1 + margin) kMinKneeSine), so that a point accepted with margin > 0 is one the reference
/// accepts too despite rounding; margin = 0 gives the reference's tests exactly.
inline bool algebraic_ik(const Vec5& l, double L, const Vec3& p, Trig& tr, double margin = 0.0) {
  // Rear leg: r = |hip|; the knee is a e + b n with e = hip / r, n = (e_y, -e_x) (e turned
  // towards +x), a = l1 cos(beta) = (l1^2 + r^2 - l2^2) / (2 r), b = l1 sin(beta) >= 0.
  const double lo = 1.0 - margin, hi = 1.0 + margin;
  const double xh = p[kHipX], yh = p[kHipY];
  const double r = std::sqrt(xh * xh + yh * yh);
  if (!(r < (l[0] + l[1]) * lo) || !(r > std::abs(l[0] - l[1]) * hi)) return false;
  const double a_r = (l[0] * l[0] + r * r - l[1] * l[1]) / (2.0 * r);
  const double b_r = std::sqrt(std::max(0.0, l[0] * l[0] - a_r * a_r));
  const double knee_x = (a_r * xh + b_r * yh) / r, knee_y = (a_r * yh - b_r * xh) / r;
  tr.s[0] = knee_x / l[0];
  tr.c[0] = knee_y / l[0];
  tr.s[1] = (xh - knee_x) / l[1];
  tr.c[1] = (yh - knee_y) / l[1];
  // Front leg: v = foot - hip, q = |v|; the knee is hip + a' e - b' n with e = v / q,
  // a' = l4 cos(gamma) = (l4^2 + q^2 - l5^2) / (2 q), b' = l4 sin(gamma) >= 0.
  const double vx = L - xh, vy = -yh;
  const double q = std::sqrt(vx * vx + vy * vy);
  if (!(q < (l[3] + l[4]) * lo) || !(q > std::abs(l[3] - l[4]) * hi)) return false;
  const double a_f = (l[3] * l[3] + q * q - l[4] * l[4]) / (2.0 * q);
  const double b_f = std::sqrt(std::max(0.0, l[3] * l[3] - a_f * a_f));
  const double kx = (a_f * vx - b_f * vy) / q, ky = (a_f * vy + b_f * vx) / q; // knee - hip
  tr.s[3] = kx / l[3];
  tr.c[3] = ky / l[3];
  tr.s[4] = (vx - kx) / l[4];
  tr.c[4] = (vy - ky) / l[4];
  // The torso: the only trigonometric call of the evaluation (SLEEF's, as the lanes').
  lanes::sincos(p[kTrunk], tr.s[2], tr.c[2]);
  tr.differences();
  // det [R; J] = l1 l2 sin(th1 - th2) l4 l5 sin(th4 - th5): a (nearly) straight knee is the
  // reference's to report (status singular).
  const double min_sine = kMinKneeSine * hi;
  return !(std::abs(tr.sd[0][1]) < min_sine || std::abs(tr.sd[3][4]) < min_sine);
}

/// The link angles of the configuration p whose sines and cosines algebraic_ik put in `tr`
/// (L the step length), on the reference inverse_kinematics' branches (model/kinematics.cpp):
/// theta_1 = angle(hip) + beta and theta_4 = angle(foot - hip) - gamma, the knee angles beta,
/// gamma in [0, pi] from the link directions u_i = (s_i, c_i) (fused_closed_loop.md, "2.
/// Inverse kinematics": u_1 = cos beta e + sin beta n, u_4 = cos gamma e' - sin gamma n'),
/// the thighs' (rear) and shanks' (front) angles of their directions, theta_3 = p_3.  Six
/// atan2 calls; the same angles as the reference to rounding.
inline Vec5 link_angles(const Trig& tr, double L, const Vec3& p) {
  // atan2 of u = (sin, cos) measured from the upward vertical; links pointing down (centre
  // pi) on (0, 2 pi], as the reference's vector_angle.
  const auto angle = [](double x, double y, bool down) {
    const double a = std::atan2(x, y);
    return down && a < 0.0 ? a + 2.0 * M_PI : a;
  };
  const double xh = p[kHipX], yh = p[kHipY];
  const double vx = L - xh, vy = -yh;
  Vec5 theta;
  // cos beta = u_1 . hip / r, sin beta = u_1 . n r / r with n r = (y_h, -x_h).
  theta[0] = angle(xh, yh, false) + std::atan2(tr.s[0] * yh - tr.c[0] * xh, tr.s[0] * xh + tr.c[0] * yh);
  theta[1] = angle(tr.s[1], tr.c[1], false);
  theta[2] = p[kTrunk];
  // cos gamma = u_4 . v / q, sin gamma = -u_4 . n' q / q with n' q = (v_y, -v_x).
  theta[3] = angle(vx, vy, true) - std::atan2(tr.c[3] * vx - tr.s[3] * vy, tr.s[3] * vx + tr.c[3] * vy);
  theta[4] = angle(tr.s[4], tr.c[4], true);
  return theta;
}

/// theta_dot = W^-1 [v; 0] of (8) for the lengths l (a side's), W = [R; J]: the hip rows of R
/// and the first two columns of J are the same 2x2 block A = [l1 c1, l2 c2; -l1 s1, -l2 s2], so
///   (th1_dot, th2_dot) = A^-1 v_12,  th3_dot = v_3,  (th4_dot, th5_dot) = -F^-1 v_12,
/// F = [l4 c4, l5 c5; -l4 s4, -l5 s5] (the front leg's block of J).
inline Vec5 joint_velocity_of(const Vec5& l, const Trig& tr, const Vec3& v) {
  Vec5 w;
  const Vec2 rear = solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], v[0], v[1]);
  const Vec2 front = solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], -v[0], -v[1]);
  w << rear[0], rear[1], v[2], front[0], front[1];
  return w;
}

/// W^-1 [a; b] of (9) with a general right-hand side: x_12 = A^-1 a_12, x_3 = a_3,
/// x_45 = F^-1 (b - A x_12).
inline Vec5 stacked_solve(const Vec5& l, const Trig& tr, const Vec3& a, const Vec2& b) {
  Vec5 x;
  const Vec2 rear = solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], a[0], a[1]);
  const double r0 = b[0] - (l[0] * tr.c[0] * rear[0] + l[1] * tr.c[1] * rear[1]);
  const double r1 = b[1] - (-l[0] * tr.s[0] * rear[0] - l[1] * tr.s[1] * rear[1]);
  const Vec2 front = solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], r0, r1);
  x << rear[0], rear[1], a[2], front[0], front[1];
  return x;
}

/// D (A1) of a side at the angles of `tr`: D_ij = p_ij cos(theta_i - theta_j).
inline Mat5 inertia(const ModelSide& sd, const Trig& tr) {
  Mat5 D;
  for (int i = 0; i < kNumLinks; ++i)
    for (int j = 0; j < kNumLinks; ++j)
      D(i, j) = sd.P(i, j) * tr.cd[i][j];
  return D;
}

/// Columns of J^T (6): (a_i l_i c_i) and (-a_i l_i s_i).
inline void jacobian_rows(const ModelSide& sd, const Trig& tr, Vec5& jx, Vec5& jy) {
  for (int i = 0; i < kNumLinks; ++i) {
    jx[i] = sd.al[i] * tr.c[i];
    jy[i] = -sd.al[i] * tr.s[i];
  }
}

/// The centre of mass's acceleration of a side's link centres [m/s^2],
///   a_com = sum_i g_i (c_i th_dd_i - s_i w2_i, -s_i th_dd_i - c_i w2_i) / (M g)
/// (model/contact.hpp, com_acceleration, from the shared sines and cosines; g_i = m-weighted
/// centre distances of (A3), w2_i = theta_dot_i^2), for the ground force of the torque
/// distributions and the rear foot's momentum balance.  One code for the scalar fused path
/// (V = double) and the lanes (V = lanes::D2, D4; `tr` a Trig or its lanes' twin): the same
/// operations in the same order, so a lane is the scalar value bit for bit.
template <class V, class Tr, class Vec>
inline void com_acceleration(const ModelSide& sd, const Tr& tr, const Vec& th_dd, const Vec& w2, V (&a)[2]) {
  const double scale = 1.0 / (sd.mass * sd.g);
  a[0] = a[1] = V{};
  for (int i = 0; i < kNumLinks; ++i) {
    a[0] += scale * sd.gc[i] * (tr.c[i] * th_dd[i] - tr.s[i] * w2[i]);
    a[1] += scale * sd.gc[i] * (-tr.s[i] * th_dd[i] - tr.c[i] * w2[i]);
  }
}

/// The reduced model's input matrix C = R D^-1 - S_c1 S_c2^-1 J D^-1 of (13) at the angles of
/// `tr` (a function of the angles alone: D, R and J are), with the intermediate products the
/// controller reuses (fused_closed_loop.md, "The controller").  With D = L L^T, the forward
/// substitutions Ybar = L^-1 J^T (5x2) and Zbar = L^-1 R^T (5x3; R^T's trunk column is e_3)
/// give every product of (11) without the back substitutions: S_c2 = J D^-1 J^T =
/// Ybar^T Ybar, S_c1 = R D^-1 J^T = Zbar^T Ybar.  Then
///   C^T = L^-T (Zbar - Ybar K^T),  K = S_c1 S_c2^-1 (3x2),
/// three back substitutions.
struct InputMatrix {
  Cholesky<5> D;                 ///< D = L L^T
  Vec5 Yx, Yy;                   ///< Ybar = L^-1 J^T, by column
  Sym2 Sc2;                      ///< S_c2 = Ybar^T Ybar
  Eigen::Matrix<double, 3, 2> K; ///< S_c1 S_c2^-1
  Mat35 C;                       ///< C of (13)
  /// False when D is not (numerically) positive definite.
  bool compute(const ModelSide& m, const Trig& tr) {
    if (!factor(m, tr)) return false;
    finish(m, tr);
    return true;
  }
  /// The first half of compute: D = L L^T, Ybar and S_c2 -- all that the plant's
  /// acceleration needs (FusedClosedLoop::fused_point).  False when D is not (numerically)
  /// positive definite.
  bool factor(const ModelSide& m, const Trig& tr) {
    if (!D.factor(inertia(m, tr))) return false;
    Vec5 jx, jy;
    jacobian_rows(m, tr, jx, jy);
    Yx = D.forward(jx);
    Yy = D.forward(jy);
    Sc2 = Sym2(Yx.dot(Yx), Yx.dot(Yy), Yy.dot(Yy));
    return true;
  }
  /// The second half, after factor: K and C (the output rows need the plant's).
  void finish(const ModelSide& m, const Trig& tr) {
    Vec5 rx = Vec5::Zero(), ry = Vec5::Zero(), e3 = Vec5::Zero();
    rx[0] = m.l[0] * tr.c[0];
    rx[1] = m.l[1] * tr.c[1];
    ry[0] = -m.l[0] * tr.s[0];
    ry[1] = -m.l[1] * tr.s[1];
    e3[2] = 1.0;
    const Vec5 Zx = D.forward(rx), Zy = D.forward(ry), Zt = D.forward(e3);
    Eigen::Matrix<double, 3, 2> Sc1;
    Sc1 << Zx.dot(Yx), Zx.dot(Yy), Zy.dot(Yx), Zy.dot(Yy), Zt.dot(Yx), Zt.dot(Yy);
    // K = S_c1 S_c2^-1, row by row (S_c2 symmetric).
    for (int i = 0; i < kNumCoords; ++i)
      K.row(i) = Sc2.solve(Sc1.row(i).transpose()).transpose();
    C.row(0) = D.backward(Zx - K(0, 0) * Yx - K(0, 1) * Yy).transpose();
    C.row(1) = D.backward(Zy - K(1, 0) * Yx - K(1, 1) * Yy).transpose();
    C.row(2) = D.backward(Zt - K(2, 0) * Yx - K(2, 1) * Yy).transpose();
  }
};

/// H theta_dot + G of (A2)-(A3) of a side at the shared angles of `tr` [N m]:
///   (H theta_dot + G)_i = sum_j p_ij sin(theta_i - theta_j) theta_dot_j^2 - g_i s_i,
/// w2 the squared joint rates theta_dot_j^2.
inline Vec5 bias(const ModelSide& sd, const Trig& tr, const Vec5& w2) {
  Vec5 h;
  for (int i = 0; i < kNumLinks; ++i) {
    double acc = -sd.gc[i] * tr.s[i];
    for (int j = 0; j < kNumLinks; ++j)
      acc += sd.P(i, j) * tr.sd[i][j] * w2[j];
    h[i] = acc;
  }
  return h;
}

/// The plant's constrained acceleration under the generalized torque T (fused_closed_loop.md,
/// "3. The plant's acceleration through the Schur complement"): the saddle-point system
/// [D -J^T; J 0] [theta_ddot; lambda] = [T - H; -Jdot theta_dot] of (2) with (1), by
///   z = D^-1 (T - H),  lambda = -S_c2^-1 (Jdot theta_dot + J z),  theta_ddot = z + D^-1 J^T lambda,
///   p_ddot = R theta_ddot + Rdot theta_dot   (9), (12b), (13).
/// With D = L L^T and the forward substitutions Pbar = L^-1 J^T, zbar = L^-1 (T - H)
/// (InputMatrix::factor): S_c2 = Pbar^T Pbar, J z = Pbar^T zbar, theta_ddot = L^-T (zbar +
/// Pbar lambda).  `w2` = theta_dot_i^2 [rad^2/s^2].  Fills the factorization `plant`, H theta_dot
/// + G `h` [N m], Jdot theta_dot [m/s^2], lambda (the front foot's force [N]), theta_ddot
/// [rad/s^2] and p_ddot [m/s^2, rad/s^2].  False when D is not (numerically) positive definite
/// or p_ddot is not finite.  One code for the closed loop (FusedClosedLoop::fused_point) and the
/// hold intervals of the sampled-data loop (FusedHoldPlant, sim/fused_hold.hpp).
inline bool constrained_acceleration(const ModelSide& pl, const Trig& tr, const Vec5& w2, const Vec5& T,
                                     InputMatrix& plant, Vec5& h, Vec2& J_dot_w, Vec2& lambda, Vec5& th_dd,
                                     Vec3& p_ddot) {
  if (!plant.factor(pl, tr)) return false;
  const Cholesky<5>& D = plant.D;
  h = bias(pl, tr, w2);
  const Vec5 &Px = plant.Yx, &Py = plant.Yy;
  const Vec5 zb = D.forward(T - h);
  const Sym2& S = plant.Sc2;
  double jdx = 0.0, jdy = 0.0; // Jdot theta_dot of (7)
  for (int i = 0; i < kNumLinks; ++i) {
    jdx -= pl.al[i] * tr.s[i] * w2[i];
    jdy -= pl.al[i] * tr.c[i] * w2[i];
  }
  J_dot_w = Vec2(jdx, jdy);
  lambda = -S.solve(Vec2(jdx + Px.dot(zb), jdy + Py.dot(zb)));
  th_dd = D.backward(zb + lambda[0] * Px + lambda[1] * Py);
  const Vec5& l = pl.l;
  p_ddot[0] = l[0] * tr.c[0] * th_dd[0] + l[1] * tr.c[1] * th_dd[1] -
              (l[0] * tr.s[0] * w2[0] + l[1] * tr.s[1] * w2[1]);
  p_ddot[1] = -l[0] * tr.s[0] * th_dd[0] - l[1] * tr.s[1] * th_dd[1] -
              (l[0] * tr.c[0] * w2[0] + l[1] * tr.c[1] * w2[1]);
  p_ddot[2] = th_dd[2];
  return p_ddot.allFinite();
}

/// The same C of (13) in the task-space form used by the design along the reference
/// (fused_closed_loop.md, "The setup"):
///   C = (X^T D X)^-1 X^T,  X = W^-1 [I_3; 0] (5x3),
/// X^T D X the inertia of the constrained robot in the task coordinates p and X^T the map of
/// joint torques to task-space forces.  By the block structure of W = [R; J] (as in
/// joint_velocity_of) the columns of X are (A^-1 e_k, 0, -F^-1 e_k) for k = 1, 2 and e_3, two
/// 2x2 inverses of determinants l1 l2 sin(th1 - th2) and l4 l5 sin(th4 - th5); then one 3x3
/// Cholesky factorisation and five 3x3 solves.  False when X^T D X is not (numerically)
/// positive definite.  Equal to InputMatrix::C to rounding, with shorter dependency chains.
inline bool task_space_input_matrix(const ModelSide& m, const Trig& tr, Mat35& C) {
  const Vec5& l = m.l;
  // A = [l1 c1, l2 c2; -l1 s1, -l2 s2], A^-1 = [-l2 s2, -l2 c2; l1 s1, l1 c1] / det A;
  // -F^-1 = [l5 s5, l5 c5; -l4 s4, -l4 c4] / det F with F the front leg's block.
  const double inv_det_a = 1.0 / (l[0] * l[1] * tr.sd[0][1]);
  const double inv_det_f = 1.0 / (l[3] * l[4] * tr.sd[3][4]);
  Eigen::Matrix<double, 5, 3> X = Eigen::Matrix<double, 5, 3>::Zero();
  X(0, 0) = -l[1] * tr.s[1] * inv_det_a;
  X(0, 1) = -l[1] * tr.c[1] * inv_det_a;
  X(1, 0) = l[0] * tr.s[0] * inv_det_a;
  X(1, 1) = l[0] * tr.c[0] * inv_det_a;
  X(2, 2) = 1.0;
  X(3, 0) = l[4] * tr.s[4] * inv_det_f;
  X(3, 1) = l[4] * tr.c[4] * inv_det_f;
  X(4, 0) = -l[3] * tr.s[3] * inv_det_f;
  X(4, 1) = -l[3] * tr.c[3] * inv_det_f;
  const Eigen::Matrix<double, 5, 3> DX = inertia(m, tr) * X;
  const Mat3 M = X.transpose() * DX;
  Cholesky<3> chol;
  if (!chol.factor(M)) return false;
  for (int j = 0; j < kNumLinks; ++j)
    C.col(j) = chol.solve(X.row(j).transpose());
  return true;
}

} // namespace fused

/// max_nu_along_reference (control/lyapunov_design.hpp) with C_hat from the fused model: the
/// estimate's algebraic inverse kinematics at each reference point and its C of (13) in the
/// task-space form (task_space_input_matrix), which depends on the angles alone (no joint
/// velocities needed).  A point the algebraic inverse
/// kinematics does not clearly accept (out of reach, a straight knee, or within a relative
/// 1e-9 of either test), where D is not positive definite or nu comes out non-finite, is
/// evaluated by the reference (nu_at_reference_point), which also decides reachability with
/// its own message: the same DesignError, the same skipped points, nu equal to rounding.
/// `referred` (optional) receives the number of points the reference decided.
Vec3 max_nu_along_reference_fused(const BipedModel& estimate, const ControllerConfig& config,
                                  const DspReference& reference, int n_points = 101,
                                  Reach reach = Reach::kRequired, int* referred = nullptr);

} // namespace bipedmc
