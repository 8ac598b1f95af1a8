// Random parameter errors for the tests that compare two evaluations of the same model
// (tests/test_fused_closed_loop.cpp, tests/test_fused_setup.cpp).
#pragma once

#include <random>

#include "model/biped_params.hpp"

namespace bipedmc::test {

/// Signed relative errors uniform in the paper's box (m, I: 0.4; l, d: 0.1), both signs.
inline RelativeErrors random_errors(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RelativeErrors E;
  for (int i = 0; i < kNumLinks; ++i) {
    E.m[i] = 0.4 * u(rng);
    E.I[i] = 0.4 * u(rng);
    E.l[i] = 0.1 * u(rng);
    E.d[i] = 0.1 * u(rng);
  }
  return E;
}

} // namespace bipedmc::test
