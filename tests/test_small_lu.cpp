// The fixed-size LU of Radau's linear systems (src/sim/small_lu.hpp), real and complex: the
// factors reproduce P A, the solutions solve A x = b to rounding and agree with Eigen's
// PartialPivLU, the pivots are the largest |Re| + |Im|, a known small system is solved
// exactly, and a singular matrix gives non-finite solutions (what Radau's Newton iteration
// treats as divergence).
#include <cmath>
#include <complex>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "sim/small_lu.hpp"

namespace bipedmc::ode {
namespace {

using Complex = std::complex<double>;

template <class Scalar> Scalar draw(std::mt19937_64& rng);
template <> double draw<double>(std::mt19937_64& rng) {
  return std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
}
template <> Complex draw<Complex>(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double re = u(rng);
  return {re, u(rng)};
}

template <class Scalar, int N> Eigen::Matrix<Scalar, N, N> random_matrix(std::mt19937_64& rng) {
  Eigen::Matrix<Scalar, N, N> a;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i)
      a(i, j) = draw<Scalar>(rng);
  return a;
}

/// Radau's matrices: shift/h - J with a Jacobian of the closed loop's shape (fast boundary-layer
/// modes of 10^3 s^-1, slow ones, coupling) and h from 1e-5 to 1e-2 s.
template <class Scalar>
Eigen::Matrix<Scalar, 9, 9> radau_like(std::mt19937_64& rng, const Scalar& shift, double h) {
  Eigen::Matrix<double, 9, 9> J = Eigen::Matrix<double, 9, 9>::Zero();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 3; ++i) {
    J(i, 3 + i) = 1.0;          // p' = p_dot
    J(6 + i, i) = 1.0;          // e_int' = e
    for (int j = 0; j < 9; ++j) // p_dot' couples to everything
      J(3 + i, j) = (j == 3 + i ? -4e3 : 1e2) * u(rng);
  }
  Eigen::Matrix<Scalar, 9, 9> a = -J.template cast<Scalar>();
  a.diagonal().array() += shift / h;
  return a;
}

template <class Scalar, int N>
void expect_factorization_and_solution(const Eigen::Matrix<Scalar, N, N>& a, std::mt19937_64& rng) {
  using Mat = Eigen::Matrix<Scalar, N, N>;
  using Vec = Eigen::Matrix<Scalar, N, 1>;
  const SmallLu<Scalar, N> lu(a);
  ASSERT_FALSE(lu.singular());
  // P A = L U, entry by entry, to rounding of the norm of A.
  Mat pa = a;
  for (int k = 0; k < N; ++k)
    pa.row(k).swap(pa.row(lu.pivot(k)));
  const Mat L = Mat(lu.packed().template triangularView<Eigen::StrictlyLower>()) + Mat::Identity();
  const Mat U = lu.packed().template triangularView<Eigen::Upper>();
  const double norm = a.cwiseAbs().maxCoeff();
  EXPECT_LE((L * U - pa).cwiseAbs().maxCoeff(), 1e-14 * N * norm);
  // The pivots were the largest: partial pivoting on |Re| + |Im| bounds the multipliers'
  // moduli by sqrt(2) (|z| <= |Re z| + |Im z| <= sqrt(2) |z|; 1 for real matrices).
  EXPECT_LE(lu.packed().template triangularView<Eigen::StrictlyLower>().toDenseMatrix().cwiseAbs().maxCoeff(),
            std::sqrt(2.0) + 1e-15);
  const Eigen::PartialPivLU<Mat> eigen(a);
  const auto sv = Eigen::JacobiSVD<Mat>(a).singularValues(); // decreasing: the condition number
  for (int r = 0; r < 4; ++r) {
    Vec b;
    for (int i = 0; i < N; ++i)
      b[i] = draw<Scalar>(rng);
    const Vec x = lu.solve(b);
    // Backward stable: the residual at rounding of |A| |x|.
    EXPECT_LE((a * x - b).cwiseAbs().maxCoeff(), 1e-14 * N * norm * x.cwiseAbs().maxCoeff());
    // The same solution as Eigen's, to the condition number times rounding.
    const Vec y = eigen.solve(b);
    const double cond = sv[0] / sv[N - 1];
    EXPECT_LE((x - y).cwiseAbs().maxCoeff(), 1e-14 * N * cond * y.cwiseAbs().maxCoeff());
  }
}

TEST(SmallLu, RandomMatricesRealAndComplexAgreeWithEigen) {
  std::mt19937_64 rng(11);
  for (int n = 0; n < 50; ++n) {
    SCOPED_TRACE("draw " + std::to_string(n));
    expect_factorization_and_solution<double, 9>(random_matrix<double, 9>(rng), rng);
    expect_factorization_and_solution<Complex, 9>(random_matrix<Complex, 9>(rng), rng);
    expect_factorization_and_solution<double, 3>(random_matrix<double, 3>(rng), rng);
  }
}

TEST(SmallLu, RadauMatricesOfTheClosedLoopAgreeWithEigen) {
  // The shifts of RADAU5's transformed system: gamma = 1/u1 (real), alpha + i beta (complex).
  const double gamma = 3.6378342527444957, alpha = 2.6810828736277521, beta = 3.0504301992474105;
  std::mt19937_64 rng(12);
  for (double h : {1e-5, 1e-4, 1e-3, 1e-2}) {
    SCOPED_TRACE("h = " + std::to_string(h));
    for (int n = 0; n < 10; ++n) {
      expect_factorization_and_solution<double, 9>(radau_like<double>(rng, gamma, h), rng);
      expect_factorization_and_solution<Complex, 9>(radau_like<Complex>(rng, Complex(alpha, beta), h), rng);
    }
  }
}

TEST(SmallLu, KnownSystemIsSolvedExactlyWithTheLargestPivots) {
  // A needs a row interchange at once (a_00 = 0); the pivot of column 0 is row 2 (|4|), and
  // every intermediate quantity is a small dyadic rational, so x is exact.
  Eigen::Matrix3d a;
  a << 0, 2, 1, 1, 1, 1, 4, 0, 3;
  const Eigen::Vector3d x_true(1.0, -2.0, 0.5);
  const SmallLu<double, 3> lu(a);
  EXPECT_EQ(lu.pivot(0), 2);
  const Eigen::Vector3d x = lu.solve(a * x_true);
  EXPECT_EQ(x, x_true);
  // Complex: the pivot is the largest |Re| + |Im| (row 1: 3 + 3i against 4 + 0i and 1 + 1i).
  Eigen::Matrix<Complex, 3, 3> c;
  c << Complex(4, 0), Complex(1, 0), Complex(0, 0), Complex(3, 3), Complex(0, 1), Complex(1, 0),
      Complex(1, 1), Complex(0, 0), Complex(2, 0);
  const SmallLu<Complex, 3> clu(c);
  EXPECT_EQ(clu.pivot(0), 1);
  const Eigen::Matrix<Complex, 3, 1> z_true(Complex(1, -1), Complex(0.5, 2), Complex(-2, 0.25));
  const Eigen::Matrix<Complex, 3, 1> z = clu.solve(c * z_true);
  EXPECT_LE((z - z_true).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SmallLu, SingularMatrixGivesNonFiniteSolutions) {
  Eigen::Matrix3d a;
  a << 1, 2, 3, 2, 4, 6, 1, 0, 1; // row 1 = 2 row 0
  const SmallLu<double, 3> lu(a);
  EXPECT_TRUE(lu.singular());
  EXPECT_FALSE(lu.solve(Eigen::Vector3d(1, 2, 3)).allFinite());
  Eigen::Matrix<Complex, 2, 2> c;
  c << Complex(1, 1), Complex(2, 0), Complex(0, 2), Complex(2, 2); // row 1 = (1 + i) row 0
  const SmallLu<Complex, 2> clu(c);
  EXPECT_TRUE(clu.singular());
  const Eigen::Matrix<Complex, 2, 1> z =
      clu.solve(Eigen::Matrix<Complex, 2, 1>(Complex(1, 0), Complex(0, 1)));
  EXPECT_FALSE(std::isfinite(z[1].real()) && std::isfinite(z[1].imag()));
}

} // namespace
} // namespace bipedmc::ode
