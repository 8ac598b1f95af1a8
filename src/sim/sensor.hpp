// Sensing of the sampled-data controller (src/sim/implementation.md, "Sensing"): encoder
// quantization, additive measurement noise and the velocity the controller uses (measured or
// differenced, optionally filtered).  The noise at control instant j is a pure function of
// (seed, sample index, j, channel) -- a counter-based stream (base/splitmix64.hpp), not a
// sequential generator -- so a campaign stays bit-identical whatever the thread count, the
// shard split, the MPI rank count or a resume.
#pragma once

#include <cmath>
#include <cstdint>

#include "base/types.hpp"
#include "sim/implementation_config.hpp"

namespace bipedmc {

/// The key of a sample's sensing noise: the campaign's seed and the sample's index.  A plain
/// `bipedmc simulate` uses (the study's campaign.seed, 0); a campaign sample i (and its
/// replay) (the campaign's seed, i).
struct SensingStream {
  std::uint64_t seed = 0;
  std::uint64_t sample = 0;
};

/// Noise channels of one control instant: theta_1..5 are 0..4, theta_dot_1..5 are 5..9.
inline constexpr int kSensingChannels = 10;
inline constexpr int kChannelTheta = 0, kChannelThetaDot = 5;

/// A standard normal deviate as a pure function of (stream, instant j, channel): the
/// inverse normal CDF (Boost.Math) of u = (k + 1/2) 2^-53 in (0, 1), k the top 53 bits of a
/// SplitMix64 hash of (seed, domain "sensing", sample, j, channel).
double sensing_normal(const SensingStream& stream, std::uint64_t instant, int channel);

/// An encoder's reading of angle x with `counts` per revolution: the nearest multiple of
/// q = 2 pi / counts, round half away from zero (std::round); counts = 0 returns x.
double quantize_angle(double x, double counts);

/// What the controller measures at one control instant.
struct Measurement {
  Vec5 theta;
  Vec5 theta_dot;
  bool theta_exact = false;     ///< theta is the true angle (no encoder, no angle noise)
  bool theta_dot_exact = false; ///< theta_dot is the true velocity
};

/// The sensors of one run: stateless but for the differenced velocity's predecessor and the
/// filter state.  measure() must be called at j = 0, 1, 2, ... in order (the control
/// instants); each instant's noise depends on (stream, j, channel) only.
class Sensor {
public:
  Sensor(const ImplementationConfig& config, const SensingStream& stream)
      : config_(config), stream_(stream), h_(config.period()),
        filter_gain_(config.velocity_filter > 0.0 ? -std::expm1(-h_ / config.velocity_filter) : 1.0) {}

  /// The measurement at control instant j of the true (theta, theta_dot):
  ///   theta_m = Q(theta + n_theta)                               encoder of the noisy angle
  ///   measured:    theta_dot_m = theta_dot + n_theta_dot
  ///   difference:  x_j = (theta_m,j - theta_m,j-1) / h,  y_j = y_{j-1} + (1 - e^{-h/T}) (x_j - y_{j-1})
  ///                (y_j = x_j without filter); at j = 0 x_0 = y_0 = the true theta_dot (the
  ///                controller ran before the phase; its filter is at rest on the motion).
  Measurement measure(long j, const Vec5& theta, const Vec5& theta_dot);

private:
  const ImplementationConfig& config_;
  SensingStream stream_;
  double h_;
  double filter_gain_; ///< 1 - e^{-h/T}, 1 without filter
  Vec5 previous_theta_ = Vec5::Zero();
  Vec5 velocity_ = Vec5::Zero();
};

} // namespace bipedmc
