// Radau IIA of order 5 (three stages, stiffly accurate, L-stable) with adaptive steps and
// dense output: the scheme of Hairer & Wanner's RADAU5 (Solving ODEs II, 2nd ed., Sect. IV.8),
// written for a fixed, small state size.  Derivation and choices: src/sim/radau5.md.
//
//   * Stage system  Z = h (A ⊗ I) F(Z)  (Z_i = Y_i - y_n, stages at c = (4-√6)/10, (4+√6)/10, 1)
//     solved by the simplified Newton iteration with one Jacobian J ≈ ∂f/∂y: with
//     W = (T⁻¹ ⊗ I) Z, T⁻¹ A⁻¹ T = diag(γ, [[α, -β], [β, α]]), the linear system splits into
//     one real N×N system (γ/h - J) and one complex N×N system ((α + iβ)/h - J), each factorized
//     once per step size (fixed-size Eigen LU, no heap).
//   * J by forward differences (N evaluations), reused across steps while the Newton
//     iteration converges fast (rate θ ≤ 0.001), recomputed when it slows; the LU is reused
//     when the step size stays in [1, 1.2] times the old one.
//   * Error estimate of RADAU5 (an embedded order-3 solution filtered by (γ/h - J)⁻¹), step
//     size by the Gustafsson predictive controller; tolerances transformed as RADAU5 does
//     (rtol' = 0.1 rtol^(2/3), atol' = rtol' atol/rtol), so tol means what it means there.
//   * Dense output: the collocation polynomial of each accepted step.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <exception>
#include <limits>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include <Eigen/Dense>

#include "sim/radau5_stage_solver.hpp"

namespace bipedmc::ode {

/// Counters of a Radau IIA-5 run (beyond Stats), for tests and measurements.
struct Radau5Counters {
  long jacobians = 0;      ///< finite-difference Jacobians
  long decompositions = 0; ///< pairs of LU factorizations (real and complex)
  long newton_iterations = 0;
  long rejected = 0;   ///< steps rejected by the error test
  long unexpected = 0; ///< steps rejected because the Newton iteration diverged or failed
};

namespace radau5 {

// Nodes, the eigenvalue transformation T (T⁻¹ A⁻¹ T = diag(γ, [[α, -β], [β, α]])) and its
// inverse, as in RADAU5; tests/test_radau5.cpp checks them against A of Radau IIA.
inline const double kSq6 = std::sqrt(6.0);
inline const double kC1 = (4.0 - kSq6) / 10.0, kC2 = (4.0 + kSq6) / 10.0;
inline const double kC1m1 = kC1 - 1.0, kC2m1 = kC2 - 1.0, kC1mc2 = kC1 - kC2;
inline const double kDd1 = -(13.0 + 7.0 * kSq6) / 3.0, kDd2 = (-13.0 + 7.0 * kSq6) / 3.0, kDd3 = -1.0 / 3.0;
inline double eig_u1() {
  const double u1 = (6.0 + std::cbrt(81.0) - std::cbrt(9.0)) / 30.0;
  return 1.0 / u1;
}
inline double eig_alpha() {
  const double a = (12.0 - std::cbrt(81.0) + std::cbrt(9.0)) / 60.0,
               b = (std::cbrt(81.0) + std::cbrt(9.0)) * std::sqrt(3.0) / 60.0;
  return a / (a * a + b * b);
}
inline double eig_beta() {
  const double a = (12.0 - std::cbrt(81.0) + std::cbrt(9.0)) / 60.0,
               b = (std::cbrt(81.0) + std::cbrt(9.0)) * std::sqrt(3.0) / 60.0;
  return b / (a * a + b * b);
}
inline const double kU1 = eig_u1(), kAlph = eig_alpha(), kBeta = eig_beta();
inline constexpr double kT11 = 9.1232394870892942792e-02, kT12 = -0.14125529502095420843,
                        kT13 = -3.0029194105147424492e-02, kT21 = 0.24171793270710701896,
                        kT22 = 0.20412935229379993199, kT23 = 0.38294211275726193779,
                        kT31 = 0.96604818261509293619;
inline constexpr double kTi11 = 4.3255798900631553510, kTi12 = 0.33919925181580986954,
                        kTi13 = 0.54177053993587487119, kTi21 = -4.1787185915519047273,
                        kTi22 = -0.32768282076106238708, kTi23 = 0.47662355450055045196,
                        kTi31 = -0.50287263494578687595, kTi32 = 2.5719269498556054292,
                        kTi33 = -0.59603920482822492497;

/// Fixed parameters of RADAU5 (its defaults).
inline constexpr int kMaxNewton = 7;  ///< NIT
inline constexpr double kThet = 1e-3; ///< RADAU5's default: Jacobian kept while the Newton rate is below this
/// A negative `newton_tol` of integrate: RADAU5's own stopping tolerance of the Newton iteration
/// (its default WORK(4)), own_newton_tolerance(rel_tol).
inline constexpr double kRadau5Fnewt = -1.0;
/// RADAU5's default κ for a relative tolerance: min(0.03, rtol'^½), rtol' = 0.1 rel_tol^(2/3).
inline double own_newton_tolerance(double rel_tol) {
  return std::min(0.03, std::sqrt(0.1 * std::pow(rel_tol, 2.0 / 3.0)));
}
inline constexpr double kSafe = 0.9;   ///< safety factor of the step-size choice
inline constexpr double kFacl = 5.0;   ///< h_new >= h / 5
inline constexpr double kFacr = 0.125; ///< h_new <= 8 h
inline constexpr double kQuot1 = 1.0;  ///< step kept (LU reused) when h_new / h in [1, 1.2]
inline constexpr double kQuot2 = 1.2;
inline constexpr double kUround = 1e-16;  ///< rounding unit RADAU5 assumes
inline constexpr int kMaxUnexpected = 10; ///< consecutive Newton failures before giving up

/// True when `System` also evaluates several states at once: f.batch(xs, dxdts, ts, n,
/// attempted) with xs, dxdts arrays of n <= kBatch states and ts their times, each dxdts[i]
/// what f(xs[i], dxdts[i], ts[i]) gives, bit for bit, a throw the one the loop of n calls
/// would throw first, and `attempted` the number of calls that loop would have made (n, or
/// i + 1 when state i throws: for a counting wrapper; FusedClosedLoop::rhs_batch).  integrate
/// then hands f the three stages of a Newton iteration and the Jacobian's columns in batches
/// (src/sim/radau5.md, "Batches"); otherwise one by one.
template <class System, class State, class = void> struct HasBatch : std::false_type {};
template <class System, class State>
struct HasBatch<System, State,
                std::void_t<decltype(std::declval<System&>().batch(
                    std::declval<const State*>(), std::declval<State*>(), std::declval<const double*>(), 0,
                    std::declval<int&>()))>> : std::true_type {};
inline constexpr int kBatch = 4; ///< states of one batch call

/// The integration on [0, in.grid.time(n-1)], the rows observed through `in` (the driver's
/// GridLoop: observe, accept_step, done, grid, k).  `fail(what, t)` throws the driver's
/// IntegrationFailure; it is called when the Newton iteration fails kMaxUnexpected times in a
/// row or the step size underflows.  `f` may throw: at an accepted state (f(t_n, y_n), the
/// Jacobian's differences) the exception passes through; at a Newton iterate it counts as a
/// diverged iteration (below, and src/sim/radau5.md, "Failures").
/// `thet` is RADAU5's WORK(3): the Jacobian (and, for a step-size ratio in [1, 1.2], its LU
/// factors) is kept while the Newton contraction rate stays below it.  `newton_tol` is its
/// WORK(4), κ: the iteration stops when θ/(1 - θ) ‖ΔW‖ <= max(10 u/rtol', κ) (the norm weighted
/// by the tolerances); kRadau5Fnewt for RADAU5's own choice (src/sim/radau5.md).
template <int N, class State, class System, class Loop, class Fail>
void integrate(System& f, const State& x0, double abs_tol, double rel_tol, Loop& in, Fail&& fail,
               Radau5Counters* counters, double thet = kThet, double newton_tol = kRadau5Fnewt) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using CVec = Eigen::Matrix<std::complex<double>, N, 1>;
  static_assert(std::tuple_size<State>::value == static_cast<std::size_t>(N), "state size");
  Radau5Counters local;
  Radau5Counters& cnt = counters ? *counters : local;

  const auto eval = [&f](const Vec& y, double t, Vec& dy) {
    State xs, ds;
    for (int i = 0; i < N; ++i)
      xs[static_cast<std::size_t>(i)] = y[i];
    f(xs, ds, t);
    for (int i = 0; i < N; ++i)
      dy[i] = ds[static_cast<std::size_t>(i)];
  };
  const auto to_state = [](const Vec& v) {
    State s;
    for (int i = 0; i < N; ++i)
      s[static_cast<std::size_t>(i)] = v[i];
    return s;
  };
  [[maybe_unused]] const auto to_vec = [](const State& s) { // batched systems only
    Vec v;
    for (int i = 0; i < N; ++i)
      v[i] = s[static_cast<std::size_t>(i)];
    return v;
  };

  // Tolerances as RADAU5 transforms them.
  const double rtol = 0.1 * std::pow(rel_tol, 2.0 / 3.0);
  const double atol = rtol * (abs_tol / rel_tol);
  const double fnewt =
      std::max(10.0 * kUround / rtol, newton_tol < 0.0 ? own_newton_tolerance(rel_tol) : newton_tol);
  const double cfac = kSafe * (1 + 2 * kMaxNewton);

  const double t_end = in.grid.time(in.grid.n - 1);
  Vec y;
  for (int i = 0; i < N; ++i)
    y[i] = x0[static_cast<std::size_t>(i)];
  in.observe(x0);
  if (in.done()) return;

  double t = 0.0;
  double h = std::min(1e-6, t_end);
  double hold = h, hacc = h, erracc = 1e-2, faccon = 1.0, theta = thet, thqold = 0.0;
  bool first = true, reject = false, last = false, caljac = false, need_jac = true, need_lu = true;
  int unexpected = 0;
  long accepted = 0;
  std::exception_ptr refused; ///< f's last refusal of a Newton iterate, since the last accepted step
  Vec y0, scal, z1, z2, z3, f1, f2, f3, cont0, cont1, cont2, cont3, ytmp, ftmp, err;
  // y0 = f(t, y).  Only the next Jacobian (its base) and the next error estimate need it: a
  // system with a batched evaluation takes it in the same call of f.batch as the Jacobian's
  // first columns or the first Newton iteration's three stages (radau5.md, "f(y_n) in the next
  // batch"): the same values, the same evaluations counted, the same first failure.
  bool y0_pending = HasBatch<System, State>::value;
  if (y0_pending) {
    y0.setZero(); // set by the first call of f.batch, before any use
  } else {
    eval(y, t, y0);
  }
  for (int i = 0; i < N; ++i)
    scal[i] = atol + rtol * std::abs(y[i]);
  Mat J;
  // E1 = γ/h I - J and E2 = (α + iβ)/h I - J, factorized (src/sim/radau5_stage_solver.hpp).
  typename StageSolverFor<N, System>::type stages;
  double fac1 = 0.0, alphn = 0.0, betan = 0.0;
  if (0.1 * std::abs(h) >= t_end - t) last = true;
  if (t + h >= t_end) {
    h = t_end - t;
    last = true;
  }

  for (;;) {
    if (need_jac) {
      // J e_j = (f(y + δ_j e_j) - f(y)) / δ_j,  δ_j = sqrt(u max(1e-5, |y_j|)).
      if constexpr (HasBatch<System, State>::value) {
        // The same columns, kBatch differences per call of f.batch; a pending f(y) first
        // (column "-1"), before the columns that subtract it.
        for (int j0 = y0_pending ? -1 : 0; j0 < N; j0 += kBatch) {
          const int n = std::min(kBatch, N - j0);
          State xs[kBatch], ds[kBatch];
          double ts[kBatch], delts[kBatch];
          for (int b = 0; b < n; ++b) {
            const int j = j0 + b;
            if (j < 0) {
              xs[b] = to_state(y);
              ts[b] = t;
              continue;
            }
            const double ysafe = y[j];
            delts[b] = std::sqrt(kUround * std::max(1e-5, std::abs(ysafe)));
            ytmp = y;
            ytmp[j] = ysafe + delts[b];
            xs[b] = to_state(ytmp);
            ts[b] = t;
          }
          int attempted = 0;
          f.batch(xs, ds, ts, n, attempted);
          for (int b = 0; b < n; ++b) {
            ftmp = to_vec(ds[b]);
            if (j0 + b < 0) {
              y0 = ftmp;
            } else {
              J.col(j0 + b) = (ftmp - y0) / delts[b];
            }
          }
        }
        y0_pending = false;
      } else {
        for (int j = 0; j < N; ++j) {
          const double ysafe = y[j];
          const double delt = std::sqrt(kUround * std::max(1e-5, std::abs(ysafe)));
          ytmp = y;
          ytmp[j] = ysafe + delt;
          eval(ytmp, t, ftmp);
          J.col(j) = (ftmp - y0) / delt;
        }
      }
      ++cnt.jacobians;
      caljac = true;
      need_jac = false;
      need_lu = true;
    }
    if (need_lu) {
      fac1 = kU1 / h;
      alphn = kAlph / h;
      betan = kBeta / h;
      stages.factorize(J, fac1, std::complex<double>(alphn, betan));
      ++cnt.decompositions;
      need_lu = false;
    }

    // Starting values of the Newton iteration: zero, or the previous collocation polynomial.
    if (first) {
      z1.setZero();
      z2.setZero();
      z3.setZero();
      f1.setZero();
      f2.setZero();
      f3.setZero();
    } else {
      const double c3q = h / hold, c1q = kC1 * c3q, c2q = kC2 * c3q;
      for (int i = 0; i < N; ++i) {
        const double ak1 = cont1[i], ak2 = cont2[i], ak3 = cont3[i];
        const double z1i = c1q * (ak1 + (c1q - kC2m1) * (ak2 + (c1q - kC1m1) * ak3));
        const double z2i = c2q * (ak1 + (c2q - kC2m1) * (ak2 + (c2q - kC1m1) * ak3));
        const double z3i = c3q * (ak1 + (c3q - kC2m1) * (ak2 + (c3q - kC1m1) * ak3));
        z1[i] = z1i;
        z2[i] = z2i;
        z3[i] = z3i;
        f1[i] = kTi11 * z1i + kTi12 * z2i + kTi13 * z3i;
        f2[i] = kTi21 * z1i + kTi22 * z2i + kTi23 * z3i;
        f3[i] = kTi31 * z1i + kTi32 * z2i + kTi33 * z3i;
      }
    }

    // Simplified Newton iteration.
    int newt = 0;
    faccon = std::pow(std::max(faccon, kUround), 0.8);
    theta = thet;
    double dynold = 0.0;
    enum class Outcome { kConverged, kSlow, kFailed } outcome = Outcome::kConverged;
    for (;;) {
      if (newt >= kMaxNewton) {
        outcome = Outcome::kFailed;
        break;
      }
      // A Newton iterate is no state of the solution: where f refuses it (a throw: e.g. a
      // straight knee or an unreachable point of the biped), the iteration has diverged and
      // the step is retried with h / 2, as RADAU5 does when its FCN returns IERR < 0.  The
      // refusal is kept and thrown if the step fails kMaxUnexpected times in a row, so that a
      // solution which really leaves the domain ends with f's own named failure.
      bool y0_failed = false; // f refused y itself: the sample's failure, not the iterate's
      try {
        if constexpr (HasBatch<System, State>::value) {
          // The three stages in one call of f.batch (the same values and the same first throw),
          // after a pending f(y) in lane 0.
          const int lead = y0_pending ? 1 : 0;
          State xs[4], ds[4];
          double ts[4] = {t, t, t, t};
          if (lead != 0) xs[0] = to_state(y);
          ytmp = y + z1;
          xs[lead] = to_state(ytmp);
          ts[lead] = t + kC1 * h;
          ytmp = y + z2;
          xs[lead + 1] = to_state(ytmp);
          ts[lead + 1] = t + kC2 * h;
          ytmp = y + z3;
          xs[lead + 2] = to_state(ytmp);
          ts[lead + 2] = t + h;
          int attempted = 0;
          try {
            f.batch(xs, ds, ts, 3 + lead, attempted);
          } catch (...) {
            y0_failed = lead != 0 && attempted <= 1;
            if (lead != 0 && !y0_failed) {
              y0 = to_vec(ds[0]); // lane 0 was evaluated before the failing stage
              y0_pending = false;
            }
            throw;
          }
          if (lead != 0) {
            y0 = to_vec(ds[0]);
            y0_pending = false;
          }
          z1 = to_vec(ds[lead]);
          z2 = to_vec(ds[lead + 1]);
          z3 = to_vec(ds[lead + 2]);
        } else {
          ytmp = y + z1;
          eval(ytmp, t + kC1 * h, z1);
          ytmp = y + z2;
          eval(ytmp, t + kC2 * h, z2);
          ytmp = y + z3;
          eval(ytmp, t + h, z3);
        }
      } catch (...) {
        if (y0_failed) throw; // as the evaluation of f(y) after the accepted step would have
        refused = std::current_exception();
        outcome = Outcome::kFailed;
        break;
      }
      // (T⁻¹ ⊗ I) F, then the two systems.
      for (int i = 0; i < N; ++i) {
        const double a1 = z1[i], a2 = z2[i], a3 = z3[i];
        z1[i] = kTi11 * a1 + kTi12 * a2 + kTi13 * a3 - f1[i] * fac1;
        const double s2 = -f2[i], s3 = -f3[i];
        const double b2 = kTi21 * a1 + kTi22 * a2 + kTi23 * a3;
        const double b3 = kTi31 * a1 + kTi32 * a2 + kTi33 * a3;
        z2[i] = b2 + s2 * alphn - s3 * betan;
        z3[i] = b3 + s3 * alphn + s2 * betan;
      }
      z1 = stages.solve_real(z1);
      CVec zc;
      for (int i = 0; i < N; ++i)
        zc[i] = std::complex<double>(z2[i], z3[i]);
      zc = stages.solve_complex(zc);
      for (int i = 0; i < N; ++i) {
        z2[i] = zc[i].real();
        z3[i] = zc[i].imag();
      }
      ++newt;
      ++cnt.newton_iterations;
      double dyno = 0.0;
      for (int i = 0; i < N; ++i) {
        const double d1 = z1[i] / scal[i], d2 = z2[i] / scal[i], d3 = z3[i] / scal[i];
        dyno += d1 * d1 + d2 * d2 + d3 * d3;
      }
      dyno = std::sqrt(dyno / (3 * N));
      if (!std::isfinite(dyno)) {
        outcome = Outcome::kFailed;
        break;
      }
      if (newt > 1 && newt < kMaxNewton) {
        const double thq = dyno / dynold;
        theta = newt == 2 ? thq : std::sqrt(thq * thqold);
        thqold = thq;
        if (theta < 0.99) {
          faccon = theta / (1.0 - theta);
          const double dyth = faccon * dyno * std::pow(theta, kMaxNewton - 1 - newt) / fnewt;
          if (dyth >= 1.0) {
            // Would not converge in time: a smaller step.
            const double qnewt = std::max(1e-4, std::min(20.0, dyth));
            h *= 0.8 * std::pow(qnewt, -1.0 / (4.0 + kMaxNewton - 1 - newt));
            outcome = Outcome::kSlow;
            break;
          }
        } else {
          outcome = Outcome::kFailed;
          break;
        }
      }
      dynold = std::max(dyno, kUround);
      f1 += z1;
      f2 += z2;
      f3 += z3;
      z1 = kT11 * f1 + kT12 * f2 + kT13 * f3;
      z2 = kT21 * f1 + kT22 * f2 + kT23 * f3;
      z3 = kT31 * f1 + f2;
      if (faccon * dyno <= fnewt) break;
    }

    if (outcome != Outcome::kConverged) {
      if (outcome == Outcome::kFailed) {
        ++cnt.unexpected;
        if (++unexpected >= kMaxUnexpected) {
          if (refused) std::rethrow_exception(refused);
          fail("Newton iteration of radau5 failed " + std::to_string(kMaxUnexpected) + " times in a row", t);
        }
        h *= 0.5;
      }
      reject = true;
      last = false;
      if (!(h > 1e-14)) {
        if (refused) std::rethrow_exception(refused);
        fail("step size underflow (" + std::to_string(h) + " s)", t);
      }
      need_lu = true;
      if (!caljac) need_jac = true;
      continue;
    }

    // Error estimate: err = (γ/h - J)⁻¹ (f(y_n) + (d1 z1 + d2 z2 + d3 z3) / h).
    const double hee1 = kDd1 / h, hee2 = kDd2 / h, hee3 = kDd3 / h;
    f2 = hee1 * z1 + hee2 * z2 + hee3 * z3;
    err = stages.solve_real(Vec(f2 + y0));
    const auto norm = [&](const Vec& e) {
      double s = 0.0;
      for (int i = 0; i < N; ++i)
        s += (e[i] / scal[i]) * (e[i] / scal[i]);
      return std::max(std::sqrt(s / N), 1e-10);
    };
    double errn = norm(err);
    if (errn >= 1.0 && (first || reject)) {
      ytmp = y + err;
      try {
        eval(ytmp, t, f1);
        err = stages.solve_real(Vec(f1 + f2));
        errn = norm(err);
      } catch (...) { // y + err is no state either: the step is rejected
        refused = std::current_exception();
        errn = 1e10;
      }
    }
    if (!std::isfinite(errn)) errn = 1e10;

    const double fac = std::min(kSafe, cfac / (newt + 2 * kMaxNewton));
    double quot = std::max(kFacr, std::min(kFacl, std::pow(errn, 0.25) / fac));
    double hnew = h / quot;
    if (errn < 1.0) {
      // Accepted.
      unexpected = 0;
      refused = nullptr;
      first = false;
      ++accepted;
      if (accepted > 1) {
        double facgus = (hacc / h) * std::pow(errn * errn / erracc, 0.25) / kSafe;
        facgus = std::max(kFacr, std::min(kFacl, facgus));
        quot = std::max(quot, facgus);
        hnew = h / quot;
      }
      hacc = h;
      erracc = std::max(1e-2, errn);
      const double told = t;
      hold = h;
      t = last ? t_end : t + h;
      y += z3;
      for (int i = 0; i < N; ++i) {
        cont1[i] = (z2[i] - z3[i]) / kC2m1;
        const double ak = (z1[i] - z2[i]) / kC1mc2;
        double acont3 = z1[i] / kC1;
        acont3 = (ak - acont3) / kC2;
        cont2[i] = (ak - cont1[i]) / kC1m1;
        cont3[i] = cont2[i] - acont3;
      }
      cont0 = y;
      in.accept_step(to_state(y), t, hold);
      // Output rows in (told, t]: the collocation polynomial, s = (t_k - t) / h in [-1, 0].
      while (!in.done() && (in.grid.time(in.k) <= t || last)) {
        const double tk = in.grid.time(in.k);
        if (tk == t) {
          in.observe(to_state(y));
        } else {
          const double s = (tk - t) / hold;
          Vec yk = cont0 + s * (cont1 + (s - kC2m1) * (cont2 + (s - kC1m1) * cont3));
          in.observe(to_state(yk));
        }
      }
      (void)told;
      for (int i = 0; i < N; ++i)
        scal[i] = atol + rtol * std::abs(y[i]);
      caljac = false;
      if (last || in.done()) return;
      if constexpr (HasBatch<System, State>::value) {
        y0_pending = true;
      } else {
        eval(y, t, y0);
      }
      hnew = std::min(std::abs(hnew), t_end - t);
      if (reject) hnew = std::min(hnew, h);
      reject = false;
      if (t + hnew / kQuot1 >= t_end) {
        h = t_end - t;
        last = true;
      } else {
        const double qt = hnew / h;
        if (theta <= thet && qt >= kQuot1 && qt <= kQuot2) {
          continue; // same step, same J and LU
        }
        h = hnew;
      }
      need_lu = true;
      if (theta > thet) need_jac = true;
    } else {
      // Rejected.
      reject = true;
      last = false;
      if (first) {
        h *= 0.1;
      } else {
        h = hnew;
      }
      if (accepted >= 1) ++cnt.rejected;
      if (!(h > 1e-14)) {
        if (refused) std::rethrow_exception(refused);
        fail("step size underflow (" + std::to_string(h) + " s)", t);
      }
      need_lu = true;
      if (!caljac) need_jac = true;
    }
  }
}

} // namespace radau5

} // namespace bipedmc::ode
