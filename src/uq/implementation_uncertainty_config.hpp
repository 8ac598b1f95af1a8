// Implementation factors (issue #14, "In campaigns"): effects of [implementation] that a
// campaign samples as uncertain factors beside the 26 coordinates of the uncertainty box --
// the control rate, the delay, the ground's friction, the actuator lag, and factors on the
// study's torque limits and joint friction.  Each factor is a range [lo, hi]; lo = hi (the
// default) keeps the study's own [implementation] value.  The factors are extra dimensions of
// the campaign's design (src/uq/sampling.hpp), stored per sample in the campaign file with
// their names and units (src/campaign/README.md, "Implementation factors").  Units are SI.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "base/describe.hpp"
#include "sim/implementation_config.hpp"

namespace bipedmc {

/// The factors, in storage order (columns of /samples/implementation_factors).
enum ImplementationFactor {
  kFactorControlRate,       ///< implementation.control_rate [Hz]
  kFactorDelay,             ///< implementation.delay [periods]
  kFactorGroundMu,          ///< implementation.ground_mu [1]
  kFactorActuatorLag,       ///< implementation.actuator_lag [s]
  kFactorTorqueLimitScale,  ///< factor on implementation.torque_limit [1]
  kFactorJointViscousScale, ///< factor on implementation.joint_viscous [1]
  kFactorJointCoulombScale, ///< factor on implementation.joint_coulomb [1]
  kFactorEncoderBits,       ///< every link's encoder at 2^bits counts per revolution [bits]
  kFactorNoiseScale,        ///< factor on implementation.noise_theta and noise_theta_dot [1]
  kNumFactors
};

/// Name (the study key and the stored column name) and unit of each factor.
struct FactorInfo {
  const char* name;
  const char* unit;
};
inline constexpr std::array<FactorInfo, kNumFactors> kFactorInfo = {{{"control_rate", "Hz"},
                                                                     {"delay", "periods"},
                                                                     {"ground_mu", "1"},
                                                                     {"actuator_lag", "s"},
                                                                     {"torque_limit_scale", "1"},
                                                                     {"joint_viscous_scale", "1"},
                                                                     {"joint_coulomb_scale", "1"},
                                                                     {"encoder_bits", "bits"},
                                                                     {"noise_scale", "1"}}};

/// Spacing of a factor's values inside its range: uniform in the value or in its logarithm.
inline constexpr Choices<bool, 2> kFactorSpacingChoices = {{{"linear", false}, {"log", true}}};

/// One factor's range; varied when lo < hi.
struct FactorRange {
  double lo = 0.0, hi = 0.0;
  bool varied() const { return lo < hi; }
};

/// Values of the factors of one sample, kImplementationFactor order; NaN = not varied (the
/// study's own value is used).
using FactorValues = std::array<double, kNumFactors>;

/// [implementation_uncertainty] of a study file.
struct ImplementationUncertainty {
  /// Ranges per factor; the defaults (values [0, 0], scales [1, 1]) vary nothing.
  std::array<FactorRange, kNumFactors> range = {{{0.0, 0.0},
                                                 {0.0, 0.0},
                                                 {0.0, 0.0},
                                                 {0.0, 0.0},
                                                 {1.0, 1.0},
                                                 {1.0, 1.0},
                                                 {1.0, 1.0},
                                                 {0.0, 0.0},
                                                 {1.0, 1.0}}};
  bool control_rate_log = true; ///< the control rate log-uniform (true) or uniform

  bool any() const {
    for (const FactorRange& r : range)
      if (r.varied()) return true;
    return false;
  }
  /// Whether factor f is spaced in its logarithm.
  bool log_spaced(int f) const { return f == kFactorControlRate && control_rate_log; }

  /// Value of factor f at the unit coordinate u in [0, 1]: lo + u (hi - lo), or
  /// exp(ln lo + u (ln hi - ln lo)) when log spaced; u = 0 and u = 1 give lo and hi exactly
  /// (the corners design), and the value never leaves [lo, hi].
  double value(int f, double u) const {
    const FactorRange& r = range[static_cast<std::size_t>(f)];
    if (u <= 0.0) return r.lo;
    if (u >= 1.0) return r.hi;
    const double x = log_spaced(f) ? std::exp(std::log(r.lo) + u * (std::log(r.hi) - std::log(r.lo)))
                                   : r.lo + u * (r.hi - r.lo);
    return std::min(r.hi, std::max(r.lo, x));
  }
};

/// Cross-key problems: lo = hi other than the default (a fixed value belongs in
/// [implementation]), a varied control rate or ground_mu from 0, a control period longer
/// than the phase, a delay or lag without sampled-data control, a scale without the effect it
/// scales.  Keys are dotted from the study's root; empty when there is none.
inline Problem implementation_factor_problem(const ImplementationUncertainty& u,
                                             const ImplementationConfig& c, double duration) {
  const ImplementationUncertainty defaults;
  const auto key = [](int f) { return std::string("implementation_uncertainty.") + kFactorInfo[f].name; };
  const auto range_text = [&u](int f) {
    const FactorRange& r = u.range[static_cast<std::size_t>(f)];
    return "[" + format_number(r.lo) + ", " + format_number(r.hi) + "]";
  };
  for (int f = 0; f < kNumFactors; ++f) {
    const FactorRange& r = u.range[static_cast<std::size_t>(f)];
    const FactorRange& d = defaults.range[static_cast<std::size_t>(f)];
    if (!r.varied() && r.lo != d.lo)
      return {key(f),
              "lo = hi = " + format_number(r.lo) +
                  " does not vary the factor: set the fixed value in [implementation] (or give lo < hi)"};
  }
  const FactorRange& rate = u.range[kFactorControlRate];
  if (rate.varied()) {
    if (rate.lo <= 0.0)
      return {key(kFactorControlRate),
              "a varied control rate needs lo > 0 (0 is the continuous-time law), got " +
                  range_text(kFactorControlRate)};
    if (1.0 / rate.lo > duration)
      return {key(kFactorControlRate), "lo = " + format_number(rate.lo) +
                                           " Hz gives a control period longer than "
                                           "reference.duration = " +
                                           format_number(duration) + " s"};
  }
  const bool sampled = c.sampled() || rate.varied();
  for (int f : {kFactorDelay, kFactorActuatorLag, kFactorEncoderBits})
    if (u.range[static_cast<std::size_t>(f)].varied() && !sampled)
      return {key(f), "needs sampled-data control (implementation.control_rate > 0 or a varied "
                      "implementation_uncertainty.control_rate), got " +
                          range_text(f)};
  if (u.range[kFactorGroundMu].varied() && u.range[kFactorGroundMu].lo <= 0.0)
    return {key(kFactorGroundMu),
            "a varied ground_mu needs lo > 0 (0 is unlimited friction), got " + range_text(kFactorGroundMu)};
  struct Scaled {
    int f;
    bool present;
    const char* base;
  };
  const bool noisy = (c.noise_theta.array() != 0.0).any() || (c.noise_theta_dot.array() != 0.0).any();
  const Scaled scaled[4] = {
      {kFactorNoiseScale, noisy, "implementation.noise_theta and noise_theta_dot"},
      {kFactorTorqueLimitScale, c.limited(), "implementation.torque_limit"},
      {kFactorJointViscousScale, (c.joint_viscous.array() != 0.0).any(), "implementation.joint_viscous"},
      {kFactorJointCoulombScale, (c.joint_coulomb.array() != 0.0).any(), "implementation.joint_coulomb"}};
  for (const Scaled& s : scaled)
    if (u.range[static_cast<std::size_t>(s.f)].varied() && !s.present)
      return {key(s.f),
              std::string("scales ") + s.base + ", which is 0 (off): set it, got " + range_text(s.f)};
  return {};
}

/// [implementation_uncertainty] of a study file.
template <class Archive> void describe(Archive& a, ImplementationUncertainty& u) {
  using R = std::array<FactorRange, kNumFactors>::size_type;
  const auto pair = [&](int f, const char* doc, Interval range) {
    FactorRange& r = u.range[static_cast<R>(f)];
    a.range_pair(kFactorInfo[static_cast<R>(f)].name, r.lo, r.hi,
                 {kFactorInfo[static_cast<R>(f)].unit, doc, range});
  };
  pair(kFactorControlRate,
       "range of the control rate f_c sampled per sample (lo > 0); lo = hi: implementation's",
       range::closed(0.0, 1e6));
  a.choice("control_rate_spacing", u.control_rate_log, kFactorSpacingChoices,
           {"", "control rate uniform in f_c (linear) or in ln f_c (log)"});
  pair(kFactorDelay, "range of the computation delay (needs sampled-data control); lo = hi: implementation's",
       range::closed(0.0, 10.0));
  pair(kFactorGroundMu, "range of the available ground friction (lo > 0); lo = hi: implementation's",
       range::closed(0.0, 10.0));
  pair(kFactorActuatorLag,
       "range of the actuator time constant (needs sampled-data control); lo = hi: implementation's",
       range::closed(0.0, 1.0));
  pair(kFactorTorqueLimitScale, "range of a factor on implementation.torque_limit (all actuators)",
       range::left_open(0.0, 100.0));
  pair(kFactorJointViscousScale, "range of a factor on implementation.joint_viscous (all joints)",
       range::closed(0.0, 100.0));
  pair(kFactorJointCoulombScale, "range of a factor on implementation.joint_coulomb (all joints)",
       range::closed(0.0, 100.0));
  pair(kFactorEncoderBits,
       "range of the encoder resolution, 2^bits counts/rev on every link (needs sampled-data control); "
       "uniform in bits = log-uniform in counts",
       range::closed(0.0, 48.0));
  pair(kFactorNoiseScale, "range of a factor on implementation.noise_theta and noise_theta_dot (all links)",
       range::closed(0.0, 100.0));
}

/// The study's implementation with the factor values of one sample applied (NaN: kept).
inline ImplementationConfig with_factors(ImplementationConfig c, const FactorValues& v) {
  const auto given = [&v](int f) { return !std::isnan(v[static_cast<std::size_t>(f)]); };
  if (given(kFactorControlRate)) c.control_rate = v[kFactorControlRate];
  if (given(kFactorDelay)) c.delay = v[kFactorDelay];
  if (given(kFactorGroundMu)) c.ground_mu = v[kFactorGroundMu];
  if (given(kFactorActuatorLag)) c.actuator_lag = v[kFactorActuatorLag];
  if (given(kFactorTorqueLimitScale)) c.torque_limit *= v[kFactorTorqueLimitScale];
  if (given(kFactorJointViscousScale)) c.joint_viscous *= v[kFactorJointViscousScale];
  if (given(kFactorJointCoulombScale)) c.joint_coulomb *= v[kFactorJointCoulombScale];
  if (given(kFactorEncoderBits)) {
    c.encoder_counts.setConstant(std::exp2(v[kFactorEncoderBits]));
    c.encoder_bits.setZero();
  }
  if (given(kFactorNoiseScale)) {
    c.noise_theta *= v[kFactorNoiseScale];
    c.noise_theta_dot *= v[kFactorNoiseScale];
  }
  return c;
}

/// No factor given: every value NaN.
inline FactorValues no_factors() {
  FactorValues v;
  v.fill(std::numeric_limits<double>::quiet_NaN());
  return v;
}

} // namespace bipedmc
