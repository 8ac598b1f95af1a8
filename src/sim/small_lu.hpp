// LU factorization with partial pivoting of a small fixed-size matrix, real or complex: the
// two linear systems of Radau IIA-5's simplified Newton iteration (src/sim/radau5.hpp: the
// real (γ/h - J) and the complex ((α + iβ)/h - J), N = 9).
//
// Why not Eigen::PartialPivLU: for a fixed 9×9 matrix Eigen runs its generic blocked code
// (triangular_solve_matrix, gemm_pack_rhs and gebp_kernel, __divdc3 for every complex division);
// `perf` of a default paper sample put Radau's linear algebra at ≈ 15 % of the sample.  The
// loops below are the unblocked right-looking elimination (LAPACK's xGETF2, the algorithm of
// RADAU5's DEC and DECC) and the two triangular solves of xGETRS, column oriented for Eigen's
// column-major storage, with the sizes known at compile time:
// results/performance.md ("Issue #13, step 4", BM_Lu*) measures both on the same matrices and
// tests/test_small_lu.cpp checks the factors and the solutions.
//
//   P A = L U,  L unit lower triangular, U upper triangular, P the row interchanges;
//   the pivot of column k is the entry of largest |Re| + |Im| (|.| for real) on or below the
//   diagonal (RADAU5's DECC and LINPACK's cabs1), the first one for ties.
//
// A zero pivot (A singular to working precision) is not refused: its reciprocal is inf, the
// solutions are not finite, and Radau's Newton iteration treats them as a diverged iteration
// (step size halved), as it did with Eigen's factorization.  singular() tells.
#pragma once

#include <array>
#include <cmath>
#include <complex>

#include <Eigen/Core>

namespace bipedmc::ode {

namespace small_lu_detail {

inline double cabs1(double a) {
  return std::abs(a);
}
inline double cabs1(const std::complex<double>& a) {
  return std::abs(a.real()) + std::abs(a.imag());
}

/// 1 / a, without the scaling of the library's complex division (__divdc3): the pivots here
/// are O(1/h) to O(|J|), far from overflow and underflow.  1 / 0 = inf (singular).
inline double reciprocal(double a) {
  return 1.0 / a;
}
inline std::complex<double> reciprocal(const std::complex<double>& a) {
  const double d = a.real() * a.real() + a.imag() * a.imag();
  return {a.real() / d, -a.imag() / d};
}

/// x - a b, complex multiplication written out (no NaN recovery through __muldc3: the inputs
/// are finite or the result is discarded as not finite anyway).
inline double minus_product(double x, double a, double b) {
  return x - a * b;
}
inline std::complex<double> minus_product(const std::complex<double>& x, const std::complex<double>& a,
                                          const std::complex<double>& b) {
  return {x.real() - (a.real() * b.real() - a.imag() * b.imag()),
          x.imag() - (a.real() * b.imag() + a.imag() * b.real())};
}

inline double product(double a, double b) {
  return a * b;
}
inline std::complex<double> product(const std::complex<double>& a, const std::complex<double>& b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

} // namespace small_lu_detail

template <class Scalar, int N> class SmallLu {
public:
  using Mat = Eigen::Matrix<Scalar, N, N>;
  using Vec = Eigen::Matrix<Scalar, N, 1>;

  SmallLu() = default;
  explicit SmallLu(const Mat& a) { compute(a); }

  /// Factorizes a (xGETF2): lu_ holds L below the diagonal (the multipliers, with the
  /// sign of L) and U on and above it; inv_diag_ the reciprocals of U's diagonal.
  void compute(const Mat& a) {
    using namespace small_lu_detail;
    lu_ = a;
    singular_ = false;
    for (int k = 0; k < N; ++k) {
      int p = k;
      double big = cabs1(lu_(k, k));
      for (int i = k + 1; i < N; ++i) {
        const double v = cabs1(lu_(i, k));
        if (v > big) big = v, p = i;
      }
      piv_[static_cast<size_t>(k)] = p;
      if (p != k) lu_.row(k).swap(lu_.row(p)); // the whole row: L's part too (LAPACK's layout)
      singular_ = singular_ || big == 0.0;
      const Scalar r = reciprocal(lu_(k, k));
      inv_diag_[static_cast<size_t>(k)] = r;
      for (int i = k + 1; i < N; ++i)
        lu_(i, k) = product(lu_(i, k), r); // l_ik = a_ik / u_kk
      for (int j = k + 1; j < N; ++j) {
        const Scalar ukj = lu_(k, j);
        for (int i = k + 1; i < N; ++i)
          lu_(i, j) = minus_product(lu_(i, j), lu_(i, k), ukj);
      }
    }
  }

  /// x with A x = b (xGETRS): P b, then L y = P b forward, then U x = y backward.
  Vec solve(const Vec& b) const {
    using namespace small_lu_detail;
    Vec x = b;
    for (int k = 0; k < N; ++k) {
      const int p = piv_[static_cast<size_t>(k)];
      if (p != k) std::swap(x[k], x[p]);
    }
    for (int k = 0; k < N - 1; ++k) {
      const Scalar xk = x[k];
      for (int i = k + 1; i < N; ++i)
        x[i] = minus_product(x[i], lu_(i, k), xk);
    }
    for (int k = N - 1; k >= 0; --k) {
      x[k] = product(x[k], inv_diag_[static_cast<size_t>(k)]);
      const Scalar xk = x[k];
      for (int i = 0; i < k; ++i)
        x[i] = minus_product(x[i], lu_(i, k), xk);
    }
    return x;
  }

  /// True when a pivot was exactly zero (the solutions are then not finite).
  bool singular() const { return singular_; }
  /// The packed factors: L strictly below the diagonal (unit diagonal implied), U on and above.
  const Mat& packed() const { return lu_; }
  /// Row interchanges: at step k rows k and pivot(k) were swapped.
  int pivot(int k) const { return piv_[static_cast<size_t>(k)]; }

private:
  Mat lu_ = Mat::Zero();
  std::array<int, N> piv_{};
  std::array<Scalar, N> inv_diag_{};
  bool singular_ = false;
};

} // namespace bipedmc::ode
