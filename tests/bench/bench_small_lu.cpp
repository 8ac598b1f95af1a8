// Radau's two 9x9 linear systems factorized and solved: the project's fixed-size LU
// (src/sim/small_lu.hpp) against Eigen's PartialPivLU on the same matrices (results/
// performance.md, "Issue #13, step 4").  One iteration = one factorization and 7 solves, what
// a Radau step does on average at 1e-10 (about 2-3 Newton iterations and the error estimate)
// when its step size changed.
#include <complex>
#include <random>

#include <Eigen/Dense>
#include <benchmark/benchmark.h>

#include "sim/small_lu.hpp"

namespace {

using Complex = std::complex<double>;

/// shift/h - J for a random J of the closed loop's shape, as tests/test_small_lu.cpp.
template <class Scalar> Eigen::Matrix<Scalar, 9, 9> radau_matrix(const Scalar& shift) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix<double, 9, 9> J = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i = 0; i < 3; ++i) {
    J(i, 3 + i) = 1.0;
    J(6 + i, i) = 1.0;
    for (int j = 0; j < 9; ++j)
      J(3 + i, j) = (j == 3 + i ? -4e3 : 1e2) * u(rng);
  }
  Eigen::Matrix<Scalar, 9, 9> a = -J.template cast<Scalar>();
  a.diagonal().array() += shift / 2e-3;
  return a;
}

template <class Scalar> Scalar shift();
template <> double shift<double>() {
  return 3.6378342527444957;
}
template <> Complex shift<Complex>() {
  return {2.6810828736277521, 3.0504301992474105};
}

template <class Lu, class Scalar> void run(benchmark::State& state) {
  const Eigen::Matrix<Scalar, 9, 9> a = radau_matrix<Scalar>(shift<Scalar>());
  Eigen::Matrix<Scalar, 9, 1> b = Eigen::Matrix<Scalar, 9, 1>::Ones();
  for (auto _ : state) {
    benchmark::DoNotOptimize(a.data());
    Lu lu(a);
    for (int s = 0; s < 7; ++s) {
      b = lu.solve(b);
      benchmark::DoNotOptimize(b.data());
    }
  }
}

void BM_LuEigen_real(benchmark::State& state) {
  run<Eigen::PartialPivLU<Eigen::Matrix<double, 9, 9>>, double>(state);
}
void BM_LuSmall_real(benchmark::State& state) {
  run<bipedmc::ode::SmallLu<double, 9>, double>(state);
}
void BM_LuEigen_complex(benchmark::State& state) {
  run<Eigen::PartialPivLU<Eigen::Matrix<Complex, 9, 9>>, Complex>(state);
}
void BM_LuSmall_complex(benchmark::State& state) {
  run<bipedmc::ode::SmallLu<Complex, 9>, Complex>(state);
}
BENCHMARK(BM_LuEigen_real);
BENCHMARK(BM_LuSmall_real);
BENCHMARK(BM_LuEigen_complex);
BENCHMARK(BM_LuSmall_complex);

} // namespace
