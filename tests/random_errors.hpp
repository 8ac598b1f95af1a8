// Random parameter errors, feasible designs and states near the reference for the tests that
// compare two evaluations of the same model (tests/test_fused_closed_loop.cpp,
// tests/test_fused_setup.cpp, tests/test_fused_batch.cpp).
#pragma once

#include <cmath>
#include <optional>
#include <random>

#include "model/biped_params.hpp"
#include "sim/closed_loop.hpp"
#include "sim/simulate.hpp"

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

/// make_setup of `st` with random_errors drawn until the design is feasible (nu < 1), at most 20
/// draws; nullopt when none was.
inline std::optional<SimulationSetup> feasible_random_setup(const StudyConfig& st, UncertaintyMode mode,
                                                            std::mt19937_64& rng) {
  std::optional<SimulationSetup> setup;
  for (int attempt = 0; attempt < 20 && !setup; ++attempt) {
    try {
      setup.emplace(make_setup(st, mode, random_errors(rng)));
    } catch (const DesignError&) { // nu >= 1 for this estimate: draw again
    }
  }
  return setup;
}

/// A state near the reference point `ref`: deviations from 1e-5 to 1 times (2 cm, 2 cm,
/// 0.05 rad), (0.2 m/s, 0.2 m/s, 0.5 rad/s), (1e-3 m s, 1e-3 m s, 3e-3 rad s), log-uniform in
/// size -- inside the boundary layer (tanh linear) and far out.
inline State random_state_near(const ReferencePoint& ref, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), log_scale(-5.0, 0.0);
  const double scale = std::pow(10.0, log_scale(rng));
  const Vec3 dp(0.02, 0.02, 0.05), dv(0.2, 0.2, 0.5), di(1e-3, 1e-3, 3e-3);
  State x{};
  for (int c = 0; c < kNumCoords; ++c) {
    x[static_cast<size_t>(kStateP + c)] = ref.p[c] + scale * dp[c] * u(rng);
    x[static_cast<size_t>(kStatePdot + c)] = ref.p_dot[c] + scale * dv[c] * u(rng);
    x[static_cast<size_t>(kStateEint + c)] = scale * di[c] * u(rng);
  }
  return x;
}

} // namespace bipedmc::test
