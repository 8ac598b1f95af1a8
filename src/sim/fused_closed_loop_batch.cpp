// FusedClosedLoop::fused_rhs_batch and rhs_batch: fused_rhs (fused_closed_loop.cpp) on up to
// four states at once, one state per lane of a vector of doubles V (sim/lanes.hpp: D2, two
// lanes; src/sim/fused_closed_loop.md, "6. Several states at once").  Every line
// of fused_lanes is the scalar line of fused_rhs, fused_model.hpp or Eigen's fixed-size kernels
// with double replaced by V: the same operands in the same order, so that a lane's derivative
// is the scalar fused_rhs's bit for bit (tests/test_fused_batch.cpp).  Where the scalar code
// returns false, the lanes clear their bit of `ok` and go on computing (a rejected lane's
// values are never used, and nothing traps on a NaN).  Eigen's reductions are spelled out in
// the order its kernels use for these sizes (dot5, row_dot5 below).
#include <algorithm>
#include <cstddef>

#include "control/torque_distribution.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/lanes.hpp"

namespace bipedmc {

namespace {

using lanes::splat;

// --- Eigen's fixed-size reductions, in its order (SSE2 packets of two; tests check it). -----

/// Vec5::dot: the packets (0, 1) and (2, 3) summed, reduced, then the last product.
template <class V> inline V dot5(const V* a, const V* b) {
  return ((a[0] * b[0] + a[2] * b[2]) + (a[1] * b[1] + a[3] * b[3])) + a[4] * b[4];
}
/// Row i of a 3x5 (col-major) lazy product with a 5-vector or a 5x3: rows 0 and 1 are one
/// packet accumulated column by column, row 2 a scalar reduction split in halves.
template <class V> inline V row_dot5(int i, const V* q) {
  return i < 2 ? (((q[0] + q[1]) + q[2]) + q[3]) + q[4] : (q[0] + q[1]) + (q[2] + (q[3] + q[4]));
}

/// Sines and cosines of the link angles and of their differences (fused::Trig).
template <class V> struct Trig4 {
  V s[5], c[5];
  V cd[5][5], sd[5][5];
  void differences() {
    for (int i = 0; i < kNumLinks; ++i) {
      cd[i][i] = splat<V>(1.0);
      sd[i][i] = splat<V>(0.0);
      for (int j = i + 1; j < kNumLinks; ++j) {
        cd[i][j] = cd[j][i] = c[i] * c[j] + s[i] * s[j];
        sd[i][j] = s[i] * c[j] - c[i] * s[j];
        sd[j][i] = -sd[i][j];
      }
    }
  }
};

/// fused::Cholesky<N> on lanes; `ok` loses the lanes whose matrix is not positive definite.
template <class V, int N> struct Cholesky4 {
  using M = lanes::Mask<V>;
  V L[N][N];
  V inv_diag[N];
  /// A given by its lower triangle (A[i][j], i >= j).
  void factor(const V (&A)[N][N], M& ok) {
    for (int j = 0; j < N; ++j) {
      V d = A[j][j];
      for (int k = 0; k < j; ++k)
        d -= L[j][k] * L[j][k];
      ok &= d > 0.0;
      const V ljj = lanes::sqrt(d);
      inv_diag[j] = 1.0 / ljj;
      L[j][j] = ljj;
      for (int i = j + 1; i < N; ++i) {
        V v = A[i][j];
        for (int k = 0; k < j; ++k)
          v -= L[i][k] * L[j][k];
        L[i][j] = v * inv_diag[j];
      }
    }
  }
  void forward(const V* b, V* y) const {
    for (int i = 0; i < N; ++i) {
      V v = b[i];
      for (int k = 0; k < i; ++k)
        v -= L[i][k] * y[k];
      y[i] = v * inv_diag[i];
    }
  }
  void backward(V* y) const {
    for (int i = N - 1; i >= 0; --i) {
      V v = y[i];
      for (int k = i + 1; k < N; ++k)
        v -= L[k][i] * y[k];
      y[i] = v * inv_diag[i];
    }
  }
};

/// fused::Sym2 on lanes.
template <class V> struct Sym2x4 {
  V a, b, d, inv_det;
  Sym2x4(V a_, V b_, V d_) : a(a_), b(b_), d(d_), inv_det(1.0 / (a_ * d_ - b_ * b_)) {}
  void solve(V r0, V r1, V& y0, V& y1) const {
    y0 = (d * r0 - b * r1) * inv_det;
    y1 = (a * r1 - b * r0) * inv_det;
  }
};

/// fused::solve2 on lanes.
template <class V> inline void solve2(V p, V q, V r, V s, V u, V v, V& y0, V& y1) {
  const V inv_det = 1.0 / (p * s - q * r);
  y0 = (s * u - q * v) * inv_det;
  y1 = (p * v - r * u) * inv_det;
}

/// fused::algebraic_ik with margin 0.
template <class V> void algebraic_ik(const Vec5& l, double L, const V* p, Trig4<V>& tr, lanes::Mask<V>& ok) {
  const double lo = 1.0, hi = 1.0;
  const V xh = p[kHipX], yh = p[kHipY];
  const V r = lanes::sqrt(xh * xh + yh * yh);
  ok &= (r < (l[0] + l[1]) * lo) & (r > std::abs(l[0] - l[1]) * hi);
  const V a_r = (l[0] * l[0] + r * r - l[1] * l[1]) / (2.0 * r);
  const V b_r = lanes::sqrt(lanes::max<V>(splat<V>(0.0), l[0] * l[0] - a_r * a_r));
  const V knee_x = (a_r * xh + b_r * yh) / r, knee_y = (a_r * yh - b_r * xh) / r;
  tr.s[0] = knee_x / l[0];
  tr.c[0] = knee_y / l[0];
  tr.s[1] = (xh - knee_x) / l[1];
  tr.c[1] = (yh - knee_y) / l[1];
  const V vx = L - xh, vy = -yh;
  const V q = lanes::sqrt(vx * vx + vy * vy);
  ok &= (q < (l[3] + l[4]) * lo) & (q > std::abs(l[3] - l[4]) * hi);
  const V a_f = (l[3] * l[3] + q * q - l[4] * l[4]) / (2.0 * q);
  const V b_f = lanes::sqrt(lanes::max<V>(splat<V>(0.0), l[3] * l[3] - a_f * a_f));
  const V kx = (a_f * vx - b_f * vy) / q, ky = (a_f * vy + b_f * vx) / q;
  tr.s[3] = kx / l[3];
  tr.c[3] = ky / l[3];
  tr.s[4] = (vx - kx) / l[4];
  tr.c[4] = (vy - ky) / l[4];
  lanes::sincos(p[kTrunk], tr.s[2], tr.c[2]);
  tr.differences();
  const double min_sine = kMinKneeSine * hi;
  ok &= ~((lanes::abs<V>(tr.sd[0][1]) < min_sine) | (lanes::abs<V>(tr.sd[3][4]) < min_sine));
}

/// fused::joint_velocity_of on lanes.
template <class V> void joint_velocity_of(const Vec5& l, const Trig4<V>& tr, const V* v, V* w) {
  solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], v[0], v[1], w[0], w[1]);
  w[2] = v[2];
  solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], -v[0], -v[1], w[3], w[4]);
}

/// fused::stacked_solve on lanes.
template <class V> void stacked_solve(const Vec5& l, const Trig4<V>& tr, const V* a, const V* b, V* x) {
  V rear0, rear1;
  solve2(l[0] * tr.c[0], l[1] * tr.c[1], -l[0] * tr.s[0], -l[1] * tr.s[1], a[0], a[1], rear0, rear1);
  const V r0 = b[0] - (l[0] * tr.c[0] * rear0 + l[1] * tr.c[1] * rear1);
  const V r1 = b[1] - (-l[0] * tr.s[0] * rear0 - l[1] * tr.s[1] * rear1);
  x[0] = rear0;
  x[1] = rear1;
  x[2] = a[2];
  solve2(l[3] * tr.c[3], l[4] * tr.c[4], -l[3] * tr.s[3], -l[4] * tr.s[4], r0, r1, x[3], x[4]);
}

/// Lower triangle of D (A1): D_ij = p_ij cos(theta_i - theta_j) (fused::inertia).
template <class V> void inertia(const fused::ModelSide& sd, const Trig4<V>& tr, V (&D)[5][5]) {
  for (int i = 0; i < kNumLinks; ++i)
    for (int j = 0; j <= i; ++j)
      D[i][j] = sd.P(i, j) * tr.cd[i][j];
}

/// fused::jacobian_rows on lanes.
template <class V> void jacobian_rows(const fused::ModelSide& sd, const Trig4<V>& tr, V* jx, V* jy) {
  for (int i = 0; i < kNumLinks; ++i) {
    jx[i] = sd.al[i] * tr.c[i];
    jy[i] = -sd.al[i] * tr.s[i];
  }
}

/// H theta_dot + G of a side (the lambda `bias` of fused_rhs).
template <class V> void bias(const fused::ModelSide& sd, const Trig4<V>& tr, const V* w2, V* h) {
  for (int i = 0; i < kNumLinks; ++i) {
    V acc = -sd.gc[i] * tr.s[i];
    for (int j = 0; j < kNumLinks; ++j)
      acc += sd.P(i, j) * tr.sd[i][j] * w2[j];
    h[i] = acc;
  }
}

/// fused::InputMatrix on lanes (C stored by rows: C[r][i] = C(r, i)).
template <class V> struct InputMatrix4 {
  using M = lanes::Mask<V>;
  Cholesky4<V, 5> D;
  V Yx[5], Yy[5];
  Sym2x4<V> Sc2{splat<V>(1.0), splat<V>(0.0), splat<V>(1.0)};
  V K[3][2];
  V C[3][5];
  void compute(const fused::ModelSide& m, const Trig4<V>& tr, M& ok) {
    V A[5][5];
    inertia(m, tr, A);
    D.factor(A, ok);
    V jx[5], jy[5];
    jacobian_rows(m, tr, jx, jy);
    V rx[5], ry[5], e3[5];
    for (int i = 0; i < kNumLinks; ++i)
      rx[i] = ry[i] = e3[i] = splat<V>(0.0);
    rx[0] = m.l[0] * tr.c[0];
    rx[1] = m.l[1] * tr.c[1];
    ry[0] = -m.l[0] * tr.s[0];
    ry[1] = -m.l[1] * tr.s[1];
    e3[2] = splat<V>(1.0);
    D.forward(jx, Yx);
    D.forward(jy, Yy);
    V Z[3][5];
    D.forward(rx, Z[0]);
    D.forward(ry, Z[1]);
    D.forward(e3, Z[2]);
    Sc2 = Sym2x4<V>(dot5(Yx, Yx), dot5(Yx, Yy), dot5(Yy, Yy));
    for (int r = 0; r < kNumCoords; ++r)
      Sc2.solve(dot5(Z[r], Yx), dot5(Z[r], Yy), K[r][0], K[r][1]);
    for (int r = 0; r < kNumCoords; ++r) {
      for (int i = 0; i < kNumLinks; ++i)
        C[r][i] = Z[r][i] - K[r][0] * Yx[i] - K[r][1] * Yy[i];
      D.backward(C[r]);
    }
  }
};

} // namespace

template <class V>
unsigned FusedClosedLoop::fused_lanes(const State* x, State* dxdt, const double* t, int n) const {
  using M = lanes::Mask<V>;
  constexpr int kW = lanes::Traits<V>::kLanes;
  // Lanes beyond n repeat lane 0 (their results are dropped).
  const auto lane_of = [n](int lane) { return lane < n ? lane : 0; };
  M ok = lanes::all_true<V>();
  V xs[kStateSize];
  for (std::size_t i = 0; i < kStateSize; ++i) {
    double v[kW];
    for (int lane = 0; lane < kW; ++lane)
      v[lane] = x[lane_of(lane)][i];
    xs[i] = lanes::load<V>(v);
    ok &= lanes::finite(xs[i]);
  }
  const V* p = xs + kStateP;
  const V* p_dot = xs + kStatePdot;
  const V* e_int = xs + kStateEint;
  // The sides' constants stay double: double op V is the operation in every lane.
  const fused::ModelSide &pl = plant_, &m = hat_;
  const Vec5& l = pl.l;

  // --- Inverse kinematics.
  Trig4<V> tr;
  algebraic_ik(l, L_, p, tr, ok);

  V w[5], w2[5];
  joint_velocity_of(l, tr, p_dot, w);
  for (int i = 0; i < kNumLinks; ++i)
    w2[i] = w[i] * w[i];

  // --- Controller.
  InputMatrix4<V> in;
  in.compute(m, tr, ok);
  V hh[5];
  bias(m, tr, w2, hh);
  const V(&C)[3][5] = in.C;
  V wh[5];
  joint_velocity_of(m.l, tr, p_dot, wh);
  V Rdot_wh[2] = {splat<V>(0.0), splat<V>(0.0)}, Jdot_wh[2] = {splat<V>(0.0), splat<V>(0.0)};
  for (int i = 0; i < 2; ++i) {
    Rdot_wh[0] -= m.l[i] * tr.s[i] * w[i] * wh[i];
    Rdot_wh[1] -= m.l[i] * tr.c[i] * w[i] * wh[i];
  }
  for (int i = 0; i < kNumLinks; ++i) {
    Jdot_wh[0] -= m.al[i] * tr.s[i] * w[i] * wh[i];
    Jdot_wh[1] -= m.al[i] * tr.c[i] * w[i] * wh[i];
  }
  // Vec3(Rdot_wh, 0) - K Jdot_wh (the 3x2 product row by row).
  V Bp[3];
  for (int r = 0; r < kNumCoords; ++r)
    Bp[r] = (r < 2 ? Rdot_wh[r] : splat<V>(0.0)) - (in.K[r][0] * Jdot_wh[0] + in.K[r][1] * Jdot_wh[1]);

  // Tracking errors (14), (15): the reference at each lane's time.
  V ref_p[3], ref_pd[3], ref_pdd[3];
  for (int lane = 0; lane < kW; ++lane) {
    const ReferencePoint ref = reference_.reference().at(t[lane_of(lane)]);
    for (int i = 0; i < kNumCoords; ++i) {
      ref_p[i][lane] = ref.p[i];
      ref_pd[i][lane] = ref.p_dot[i];
      ref_pdd[i][lane] = ref.p_ddot[i];
    }
  }
  V e[3], e_dot[3], s[3], u[3];
  for (int i = 0; i < kNumCoords; ++i) {
    e[i] = p[i] - ref_p[i];
    e_dot[i] = p_dot[i] - ref_pd[i];
  }
  for (int i = 0; i < kNumCoords; ++i) {
    s[i] = e_dot[i] + 2.0 * (Lambda_[i] * e[i]) + Lambda2_[i] * e_int[i];
    u[i] = ref_pdd[i] - 2.0 * (Lambda_[i] * e_dot[i]) - Lambda2_[i] * e[i];
  }
  V k[3];
  for (int j = 0; j < kNumCoords; ++j) {
    V q[5];
    for (int i = 0; i < kNumLinks; ++i)
      q[i] = lanes::abs<V>(C[j][i]) * eta_[i];
    const V C_eta = row_dot5(j, q);
    V sw;
    if (switching_ == Switching::kTanh) {
      sw = lanes::tanh(alpha_[j] * s[j]);
    } else {
      sw = lanes::select<V>(s[j] > 0.0, splat<V>(1.0),
                            lanes::select<V>(s[j] < 0.0, splat<V>(-1.0), splat<V>(0.0)));
    }
    k[j] = sw * (C_eta + sigma_[j]);
  }
  V T[5];
  if (distribution_ == TorqueDistribution::kPseudoInverse) {
    // G = C C^T (lower triangle), T = hh + C^T G^-1 (u - Bp - k).
    V A[3][3];
    for (int i = 0; i < kNumCoords; ++i)
      for (int j = 0; j <= i; ++j) {
        V q[5];
        for (int c = 0; c < kNumLinks; ++c)
          q[c] = C[i][c] * C[j][c];
        A[i][j] = row_dot5(i, q);
      }
    Cholesky4<V, 3> G;
    G.factor(A, ok);
    V b[3], v[3];
    for (int i = 0; i < kNumCoords; ++i)
      b[i] = u[i] - Bp[i] - k[i];
    G.forward(b, v);
    G.backward(v);
    for (int i = 0; i < kNumLinks; ++i)
      T[i] = hh[i] + (C[0][i] * v[0] + C[1][i] * v[1] + C[2][i] * v[2]);
  } else {
    V p_cmd[3];
    for (int i = 0; i < kNumCoords; ++i)
      p_cmd[i] = u[i] - k[i];
    V Rdot_w[2] = {splat<V>(0.0), splat<V>(0.0)}, Jdot_w[2] = {splat<V>(0.0), splat<V>(0.0)};
    for (int i = 0; i < 2; ++i) {
      Rdot_w[0] -= m.l[i] * tr.s[i] * w2[i];
      Rdot_w[1] -= m.l[i] * tr.c[i] * w2[i];
    }
    for (int i = 0; i < kNumLinks; ++i) {
      Jdot_w[0] -= m.al[i] * tr.s[i] * w2[i];
      Jdot_w[1] -= m.al[i] * tr.c[i] * w2[i];
    }
    const V a3[3] = {p_cmd[0] - Rdot_w[0], p_cmd[1] - Rdot_w[1], p_cmd[2]};
    const V b2[2] = {-Jdot_w[0], -Jdot_w[1]};
    V th_dd[5];
    stacked_solve(m.l, tr, a3, b2, th_dd);
    V a_com[2];
    fused::com_acceleration(m, tr, th_dd, w2, a_com);
    const V F[2] = {hat_.mass * (a_com[0] + 0.0), hat_.mass * (a_com[1] + hat_.g)};
    V Gx[5], Gy[5], hbar[5];
    for (int i = 0; i < kNumLinks; ++i) {
      Gx[i] = in.Yx[i];
      Gy[i] = in.Yy[i];
    }
    in.D.backward(Gx);
    in.D.backward(Gy);
    in.D.forward(hh, hbar);
    V G[2][5], lambda_0[2];
    for (int i = 0; i < kNumLinks; ++i)
      in.Sc2.solve(Gx[i], Gy[i], G[0][i], G[1][i]);
    in.Sc2.solve(Jdot_wh[0] - dot5(in.Yx, hbar), Jdot_wh[1] - dot5(in.Yy, hbar), lambda_0[0], lambda_0[1]);
    // distribute_torque (an active-set choice with branches) lane by lane.
    for (int lane = 0; lane < kW; ++lane) {
      if (lane >= n || !ok[lane]) {
        for (int i = 0; i < kNumLinks; ++i)
          T[i][lane] = 0.0;
        continue;
      }
      Mat35 Cl;
      Vec5 hl;
      Vec3 Bl, pl_cmd;
      FrontForceMap front;
      for (int i = 0; i < kNumLinks; ++i) {
        for (int r = 0; r < kNumCoords; ++r)
          Cl(r, i) = C[r][i][lane];
        hl[i] = hh[i][lane];
        front.G(0, i) = G[0][i][lane];
        front.G(1, i) = G[1][i][lane];
      }
      for (int r = 0; r < kNumCoords; ++r) {
        Bl[r] = Bp[r][lane];
        pl_cmd[r] = p_cmd[r][lane];
      }
      front.lambda_0 = Vec2(-lambda_0[0][lane], -lambda_0[1][lane]);
      const Vec5 Tl = distribute_torque(distribution_, min_load_share_, Cl, hl, Bl, pl_cmd,
                                        Vec2(F[0][lane], F[1][lane]), front);
      for (int i = 0; i < kNumLinks; ++i)
        T[i][lane] = Tl[i];
    }
  }
  for (int i = 0; i < kNumLinks; ++i)
    ok &= lanes::finite(T[i]);

  // --- Plant.
  V A[5][5];
  inertia(pl, tr, A);
  Cholesky4<V, 5> D;
  D.factor(A, ok);
  V h[5], Jx[5], Jy[5], Th[5], Px[5], Py[5], zb[5];
  bias(pl, tr, w2, h);
  jacobian_rows(pl, tr, Jx, Jy);
  for (int i = 0; i < kNumLinks; ++i)
    Th[i] = T[i] - h[i];
  D.forward(Jx, Px);
  D.forward(Jy, Py);
  D.forward(Th, zb);
  const Sym2x4<V> S(dot5(Px, Px), dot5(Px, Py), dot5(Py, Py));
  V jdx = splat<V>(0.0), jdy = splat<V>(0.0);
  for (int i = 0; i < kNumLinks; ++i) {
    jdx -= pl.al[i] * tr.s[i] * w2[i];
    jdy -= pl.al[i] * tr.c[i] * w2[i];
  }
  V lambda[2];
  S.solve(jdx + dot5(Px, zb), jdy + dot5(Py, zb), lambda[0], lambda[1]);
  lambda[0] = -lambda[0];
  lambda[1] = -lambda[1];
  V th_dd[5];
  for (int i = 0; i < kNumLinks; ++i)
    th_dd[i] = zb[i] + lambda[0] * Px[i] + lambda[1] * Py[i];
  D.backward(th_dd);
  V p_ddot[3];
  p_ddot[0] = l[0] * tr.c[0] * th_dd[0] + l[1] * tr.c[1] * th_dd[1] -
              (l[0] * tr.s[0] * w2[0] + l[1] * tr.s[1] * w2[1]);
  p_ddot[1] = -l[0] * tr.s[0] * th_dd[0] - l[1] * tr.s[1] * th_dd[1] -
              (l[0] * tr.c[0] * w2[0] + l[1] * tr.c[1] * w2[1]);
  p_ddot[2] = th_dd[2];
  for (int i = 0; i < kNumCoords; ++i)
    ok &= lanes::finite(p_ddot[i]);

  unsigned accepted = 0u;
  for (int lane = 0; lane < n; ++lane) {
    if (!ok[lane]) continue;
    accepted |= 1u << lane;
    State& d = dxdt[lane];
    for (int i = 0; i < kNumCoords; ++i) {
      d[static_cast<std::size_t>(kStateP + i)] = p_dot[i][lane];
      d[static_cast<std::size_t>(kStatePdot + i)] = p_ddot[i][lane];
      d[static_cast<std::size_t>(kStateEint + i)] = e[i][lane];
    }
  }
  return accepted;
}

unsigned FusedClosedLoop::fused_rhs_batch(const State* x, State* dxdt, const double* t, int n) const {
  if (!covered_ || n <= 0) return 0u;
  n = std::min(n, kBatchLanes);
#if defined(__AVX__)
  // BIPEDMC_ISA = x86-64-v3: three or four states in one AVX register of four lanes, one or two
  // in a pair.  This file is compiled with -ffp-contract=off (CMakeLists.txt), so D4 and D2
  // lanes compute the same bits; the scalar fused_rhs there is contracted by the optimiser and
  // differs from them at rounding level, so that build's radau5 takes every right-hand side
  // from here (simulate.cpp; fused_closed_loop.md, section 6).
  return n > 2 ? fused_lanes<lanes::D4>(x, dxdt, t, n) : fused_lanes<lanes::D2>(x, dxdt, t, n);
#else
  // Pairs of lanes; of three states, the third in a pair of its own (its second lane repeats it).
  unsigned accepted = fused_lanes<lanes::D2>(x, dxdt, t, std::min(n, 2));
  if (n > 2) accepted |= fused_lanes<lanes::D2>(x + 2, dxdt + 2, t + 2, n - 2) << 2;
  return accepted;
#endif
}

void FusedClosedLoop::rhs_batch(const State* x, State* dxdt, const double* t, int n, LoopWorkspace& ws,
                                int* attempted) const {
  // The lanes in order, as n calls of rhs would take them: the fast path never throws, so the
  // first lane it leaves to the reference is the first whose failure (if any) is thrown.
  unsigned accepted = 0u;
  if (ws.hold == nullptr) {
    for (int i0 = 0; i0 < n; i0 += kBatchLanes)
      accepted |= fused_rhs_batch(x + i0, dxdt + i0, t + i0, std::min(kBatchLanes, n - i0)) << i0;
  }
  for (int i = 0; i < n; ++i) {
    if (attempted != nullptr) *attempted = i + 1;
    if (!(accepted >> i & 1u)) reference_.rhs(x[i], dxdt[i], t[i], ws);
  }
}

} // namespace bipedmc
