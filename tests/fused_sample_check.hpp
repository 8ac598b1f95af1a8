// One whole sample with rhs = fused (its setup and its right-hand side) against rhs =
// reference, for tests/test_fused_closed_loop.cpp and tests/test_fused_setup.cpp.
#pragma once

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "campaign/sample_metrics.hpp"
#include "config/study_config.hpp"
#include "sim/simulate.hpp"

namespace bipedmc::test {

/// The largest relative difference of the metrics above 1e-6 in size, and which one.
struct WorstMetric {
  double relative = 0.0;
  std::string name;
};

/// Simulates `st` with rhs = reference and rhs = fused and expects the same status and message,
/// the same output rows, alpha to 1e-12 relative and every metric (steps, rhs evaluations and
/// wall time aside) to 1e-8 relative with a floor of 1e-13 for metrics at rounding level (the
/// nominal tracking error).  With an exact model (nominal) alpha_required is rounding noise
/// (1e-13 s/m, where a perturbed sample's is 1 to 30): it gets a floor of 1e-11, and
/// alpha_margin = alpha / alpha_required, 1e14 or so, is compared through its reciprocal.  Returns the
/// reference's status; `compared` counts the metrics compared.
inline SimStatus expect_fused_sample_as_reference(StudyConfig st, int& compared, WorstMetric& worst) {
  st.integrator.rhs = "reference";
  const SimulationResult a = simulate(st);
  st.integrator.rhs = "fused";
  const SimulationResult b = simulate(st);
  EXPECT_EQ(a.status, b.status) << a.message << " | " << b.message;
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.t.size(), b.t.size());
  compared = 0;
  if (a.t.size() != b.t.size()) return a.status;
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_NEAR(b.controller.alpha[i], a.controller.alpha[i], 1e-12 * std::abs(a.controller.alpha[i]))
        << "alpha[" << i << "]";
  SampleMetrics ma, mb;
  compute_metrics(a, ma);
  compute_metrics(b, mb);
  EXPECT_EQ(ma.status, mb.status);
  for (int m = 0; m < kNumMetrics; ++m) {
    if (m == kSteps || m == kRhsEvaluations || m == kWallTime) continue;
    const MetricInfo& info = kMetrics[static_cast<size_t>(m)];
    for (int c = 0; c < info.cols; ++c) {
      double x = ma.at(static_cast<Metric>(m), c), y = mb.at(static_cast<Metric>(m), c);
      const std::string name = std::string(info.name) + "[" + std::to_string(c) + "]";
      if (std::isnan(x) || std::isnan(y)) {
        EXPECT_EQ(std::isnan(x), std::isnan(y)) << name;
        continue;
      }
      if (m == kAlphaMargin) {
        x = 1.0 / x;
        y = 1.0 / y;
      }
      const double floor = m == kAlphaRequired ? 1e-11 : 1e-13;
      EXPECT_NEAR(x, y, 1e-8 * std::abs(x) + floor) << name;
      if (std::abs(x) > 1e-6 && std::abs(x - y) / std::abs(x) > worst.relative)
        worst = {std::abs(x - y) / std::abs(x), name};
      ++compared;
    }
  }
  return a.status;
}

} // namespace bipedmc::test
