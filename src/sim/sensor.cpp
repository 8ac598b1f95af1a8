#include "sim/sensor.hpp"

#include <cmath>

#include <boost/math/distributions/normal.hpp>

#include "base/splitmix64.hpp"

namespace bipedmc {

namespace {
/// Domain tag of the sensing noise ("SENSING" in ASCII): its hashes are unrelated to those of
/// the sampling designs (uq/sampling.cpp, domains 1..4) under the same seed.
constexpr std::uint64_t kDomainSensing = 0x53454E53494E47ULL;
constexpr double kTwoPi = 6.283185307179586476925286766559;
} // namespace

double sensing_normal(const SensingStream& stream, std::uint64_t instant, int channel) {
  const std::uint64_t bits = splitmix64(
      splitmix64(splitmix64(splitmix64(stream.seed ^ splitmix64(kDomainSensing)) ^ stream.sample) ^ instant) ^
      static_cast<std::uint64_t>(channel));
  // u = (k + 1/2) 2^-53, k in [0, 2^53): strictly inside (0, 1), symmetric about 1/2, so the
  // quantile is finite (|z| <= 8.3) and the deviates have mean 0 exactly over all k.
  const double u = (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
  static const boost::math::normal standard;
  return boost::math::quantile(standard, u);
}

double quantize_angle(double x, double counts) {
  if (!(counts > 0.0)) return x;
  const double q = kTwoPi / counts;
  return std::round(x / q) * q;
}

Measurement Sensor::measure(long j, const Vec5& theta, const Vec5& theta_dot) {
  const ImplementationConfig& c = config_;
  const auto instant = static_cast<std::uint64_t>(j);
  Measurement m;
  const Vec5 counts = c.encoder_resolution();
  m.theta_exact = !(counts.array() > 0.0).any() && !(c.noise_theta.array() > 0.0).any();
  for (int i = 0; i < 5; ++i) {
    double x = theta[i];
    if (c.noise_theta[i] > 0.0) x += c.noise_theta[i] * sensing_normal(stream_, instant, kChannelTheta + i);
    m.theta[i] = quantize_angle(x, counts[i]);
  }
  if (c.velocity == SensedVelocity::kMeasured) {
    m.theta_dot_exact = !(c.noise_theta_dot.array() > 0.0).any();
    for (int i = 0; i < 5; ++i) {
      m.theta_dot[i] = theta_dot[i];
      if (c.noise_theta_dot[i] > 0.0)
        m.theta_dot[i] += c.noise_theta_dot[i] * sensing_normal(stream_, instant, kChannelThetaDot + i);
    }
  } else {
    if (j == 0) {
      velocity_ = theta_dot; // the controller ran before the phase: at rest on the true motion
    } else {
      const Vec5 x = (m.theta - previous_theta_) / h_;
      if (c.velocity_filter > 0.0) {
        velocity_ += filter_gain_ * (x - velocity_); // exact discretization of T y' = x - y, x held
      } else {
        velocity_ = x;
      }
    }
    m.theta_dot = velocity_;
    m.theta_dot_exact = false;
  }
  previous_theta_ = m.theta;
  return m;
}

} // namespace bipedmc
