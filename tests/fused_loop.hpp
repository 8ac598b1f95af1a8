// A setup's closed loop as simulate builds it -- the controller on the setup's estimate, the
// reference loop with the setup's implementation settings, and the fused right-hand side over
// it -- for the tests and benchmarks of the fused path (tests/test_fused_closed_loop.cpp,
// tests/test_fused_batch.cpp, tests/bench/bench_bipedmc.cpp), and the state on the reference.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>

#include "control/sliding_mode_controller.hpp"
#include "reference/dsp_reference.hpp"
#include "sim/closed_loop.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/simulate.hpp"

namespace bipedmc::test {

/// The members refer to each other (the loop to the setup and the controller, the fused loop
/// to the loop): built in place, never copied or moved.
struct FusedLoop {
  explicit FusedLoop(SimulationSetup s)
      : setup(std::move(s)), controller(setup.estimate, setup.controller),
        loop(setup.plant, controller, setup.reference, &setup.implementation), fused(loop) {}
  FusedLoop(const FusedLoop&) = delete;
  FusedLoop& operator=(const FusedLoop&) = delete;

  const SimulationSetup setup;
  const SlidingModeController controller;
  const ClosedLoop loop;
  const FusedClosedLoop fused;
};

/// The state on the reference point r: p and ṗ of the reference (plus `offset` on every
/// coordinate of p), no integral of the error.
inline State on_reference(const ReferencePoint& r, double offset = 0.0) {
  State x{};
  for (int i = 0; i < kNumCoords; ++i) {
    x[static_cast<std::size_t>(kStateP + i)] = r.p[i] + offset;
    x[static_cast<std::size_t>(kStatePdot + i)] = r.p_dot[i];
  }
  return x;
}

/// max_i |a_i - b_i| over a block of three, divided by max_i |b_i| (exact zero: absolute).
inline double block_error(const State& a, const State& b, int offset) {
  double diff = 0.0, scale = 0.0;
  for (int i = offset; i < offset + kNumCoords; ++i) {
    diff = std::max(diff, std::abs(a[static_cast<size_t>(i)] - b[static_cast<size_t>(i)]));
    scale = std::max(scale, std::abs(b[static_cast<size_t>(i)]));
  }
  return scale > 0.0 ? diff / scale : diff;
}

} // namespace bipedmc::test
