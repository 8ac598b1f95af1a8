#include "design/sampled_data_bound.hpp"

#include <algorithm>
#include <cmath>

namespace bipedmc {

double zoh_stability_limit(double delay_periods) {
  // s_{j+1} = s_j - a s_{j-D}: characteristic z^{D+1} - z^D + a = 0.  At the stability boundary
  // a root z = e^{i w} crosses the unit circle; |e^{i w} - 1| = a and the phase condition give
  // w = pi / (2D + 1) and a = 2 sin(w / 2) (tests/test_design.cpp checks the roots around it).
  const double D = std::ceil(std::max(0.0, delay_periods));
  return 2.0 * std::sin(M_PI / (2.0 * (2.0 * D + 1.0)));
}

SampledDataBound sampled_data_bound(const GainDesignResult& r, const ControllerConfig& controller,
                                    const ImplementationConfig& implementation) {
  SampledDataBound b;
  b.limit = zoh_stability_limit(implementation.delay);
  b.sampled = implementation.sampled();
  for (int i = 0; i < kNumCoords; ++i) {
    const double K = std::max(r.worst_abs_K(i, i), r.k_min);
    b.lambda[i] = K * controller.alpha[i] * (r.C_eta[i] + controller.sigma[i]);
    b.min_rate[i] = b.lambda[i] / b.limit;
    b.epsilon_needed[i] = controller.epsilon[i];
    if (b.sampled && b.min_rate[i] > implementation.control_rate)
      b.epsilon_needed[i] = controller.epsilon[i] * b.min_rate[i] / implementation.control_rate;
  }
  b.min_control_rate = b.min_rate.maxCoeff();
  b.holds = !b.sampled || implementation.control_rate >= b.min_control_rate;
  return b;
}

} // namespace bipedmc
