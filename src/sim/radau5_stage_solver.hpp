// The linear algebra of Radau IIA-5's simplified Newton iteration (src/sim/radau5.md,
// "Linear algebra" and "The tracking structure"): the two iteration matrices
//     E1 = c1 I - J,   c1 = γ/h (real),       E2 = c2 I - J,   c2 = (α + iβ)/h (complex),
// factorized once per step size and Jacobian, and solved at every Newton iteration and for
// the error estimate.  Two solvers with the same interface:
//  * GeneralStageSolver<N>: Eigen's PartialPivLU of the N x N matrices (RADAU5's DEC, DECC);
//  * TrackingStageSolver<N, M>: systems whose state is y = (q, v, w), three blocks of M
//    (N = 3M), with q' = v and w' = q - r(t) -- positions, their velocities and the integral
//    of the tracking error, as the closed loop's (p, ṗ, ∫e).  Then J = [[0, I, 0], [A, B, C],
//    [I, 0, 0]] with (A, B, C) = ∂v'/∂(q, v, w), and c I - J x = b eliminates to the M x M
//    Schur complement on the velocity block:
//        S(c) x_v = b_v + A b_q / c + C (b_w + b_q / c) / c,   S(c) = c I - B - A / c - C / c²,
//        x_q = (b_q + x_v) / c,   x_w = (b_w + x_q) / c,
//    an M x M factorization instead of an N x N one (RADAU5's M1/M2 option for second-order
//    systems does the same for q' = v alone).  The identity blocks are exact: only the middle
//    rows of the finite-difference Jacobian are used.
#pragma once

#include <complex>
#include <type_traits>

#include <Eigen/Dense>

namespace bipedmc::ode::radau5 {

/// E1 = c1 I - J and E2 = c2 I - J by Eigen's partial-pivoting LU of the whole matrices.
template <int N> class GeneralStageSolver {
public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using CVec = Eigen::Matrix<std::complex<double>, N, 1>;
  using CMat = Eigen::Matrix<std::complex<double>, N, N>;

  void factorize(const Mat& J, double c1, std::complex<double> c2) {
    const Mat e1 = c1 * Mat::Identity() - J;
    CMat e2 = -J.template cast<std::complex<double>>();
    e2.diagonal().array() += c2;
    lu1_.compute(e1);
    lu2_.compute(e2);
  }
  /// E1⁻¹ b.
  Vec solve_real(const Vec& b) const { return lu1_.solve(b); }
  /// E2⁻¹ b.
  CVec solve_complex(const CVec& b) const { return lu2_.solve(b); }

private:
  Eigen::PartialPivLU<Mat> lu1_;
  Eigen::PartialPivLU<CMat> lu2_;
};

/// E1, E2 of a system with the tracking structure (above) through the M x M Schur complements.
template <int N, int M> class TrackingStageSolver {
  static_assert(M > 0 && N == 3 * M, "the state is three blocks (q, v, w) of M");

public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using CVec = Eigen::Matrix<std::complex<double>, N, 1>;

  void factorize(const Mat& J, double c1, std::complex<double> c2) {
    real_.factorize(J, c1);
    complex_.factorize(J, c2);
  }
  Vec solve_real(const Vec& b) const { return real_.solve(b); }
  CVec solve_complex(const CVec& b) const { return complex_.solve(b); }

private:
  /// c I - J for one scalar c (double or complex): the blocks A, C of J's velocity rows, the
  /// factorized Schur complement S(c), and 1/c.
  template <class Scalar> struct Elimination {
    using Block = Eigen::Matrix<Scalar, M, M>;
    using Part = Eigen::Matrix<Scalar, M, 1>;
    using Full = Eigen::Matrix<Scalar, N, 1>;
    Block a, c_block;
    Scalar inv_c{};
    Eigen::PartialPivLU<Block> lu;

    void factorize(const Mat& J, Scalar c) {
      a = J.template block<M, M>(M, 0).template cast<Scalar>();
      const Block b = J.template block<M, M>(M, M).template cast<Scalar>();
      c_block = J.template block<M, M>(M, 2 * M).template cast<Scalar>();
      inv_c = Scalar(1.0) / c;
      // S(c) = c I - B - A / c - C / c².
      Block s = -b - a * inv_c - c_block * (inv_c * inv_c);
      s.diagonal().array() += c;
      lu.compute(s);
    }
    Full solve(const Full& rhs) const {
      const Part bq = rhs.template segment<M>(0), bv = rhs.template segment<M>(M),
                 bw = rhs.template segment<M>(2 * M);
      const Part bq_c = bq * inv_c;
      const Part xv = lu.solve(Part(bv + a * bq_c + c_block * ((bw + bq_c) * inv_c)));
      const Part xq = (bq + xv) * inv_c;
      Full x;
      x.template segment<M>(0) = xq;
      x.template segment<M>(M) = xv;
      x.template segment<M>(2 * M) = (bw + xq) * inv_c;
      return x;
    }
  };
  Elimination<double> real_;
  Elimination<std::complex<double>> complex_;
};

/// M when `System` declares the tracking structure (`static constexpr int kTrackingBlock = M;`:
/// its state is (q, v, w) in blocks of M with q' = v, w' = q - r(t), exactly), else 0.
template <class System, class = void> struct TrackingBlock : std::integral_constant<int, 0> {};
template <class System>
struct TrackingBlock<System, std::void_t<decltype(System::kTrackingBlock)>>
    : std::integral_constant<int, System::kTrackingBlock> {};

/// The stage solver integrate uses for `System`.
template <int N, class System, int M = TrackingBlock<System>::value> struct StageSolverFor {
  using type = TrackingStageSolver<N, M>;
};
template <int N, class System> struct StageSolverFor<N, System, 0> { using type = GeneralStageSolver<N>; };

} // namespace bipedmc::ode::radau5
