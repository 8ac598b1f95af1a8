// Settings of the controller as it runs on a robot (issue #14): sampled-data control with a
// zero-order hold and a computation delay, actuator limits and lag, the ground's friction,
// and plant-only joint friction.  Every effect is off by default, and then a run is
// bit-identical to the ideal continuous-time loop.  Units are SI (s, Hz, N m, rad).
// The maths is in src/sim/implementation.md.
#pragma once

#include <cmath>
#include <string>

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// How the controller obtains the link velocities under sensing (src/sim/implementation.md).
enum class SensedVelocity {
  kMeasured,   ///< true theta_dot plus noise_theta_dot (a velocity sensor)
  kDifference, ///< backward difference of the measured angles between control instants
};
inline constexpr Choices<SensedVelocity, 2> kSensedVelocityChoices = {
    {{"measured", SensedVelocity::kMeasured}, {"difference", SensedVelocity::kDifference}}};
inline const char* to_string(SensedVelocity v) {
  return choice_name(kSensedVelocityChoices, v);
}

/// [implementation] of a study file.
struct ImplementationConfig {
  /// Control rate f_c [Hz]; 0 = the ideal continuous-time law (the paper's).  With f_c > 0 the
  /// controller runs at t_j = j / f_c and its torque is held (zero-order hold) in between.
  double control_rate = 0.0;
  /// Computation delay in control periods (a fraction, whole periods, or both): the torque
  /// computed from the measurement at t_j acts from t_j + delay / f_c on [periods].
  double delay = 0.0;
  /// Torque limit of each actuator, in kActuatorNames order (rear ankle first: passive, its
  /// entry is not used and its torque stays exactly 0); 0 = unlimited [N m].
  Vec6 torque_limit = Vec6::Zero();
  /// First-order actuator lag: tau_dot = (tau_cmd - tau) / actuator_lag; 0 = none [s].
  double actuator_lag = 0.0;
  /// Largest |tau_dot| of every actuator; 0 = unlimited [N m/s].
  double rate_limit = 0.0;
  /// The ground's available friction coefficient; 0 = unlimited.  A foot with |F_x| > mu F_y
  /// at an output time ends the sample with status `slip` [-].
  double ground_mu = 0.0;
  /// Plant-only viscous joint friction tau_f = -b q_dot per joint, kActuatorNames order
  /// [N m s/rad]; the controller does not model it.
  Vec6 joint_viscous = Vec6::Zero();
  /// Plant-only Coulomb joint friction tau_f = -F_c tanh(q_dot / coulomb_width) [N m].
  Vec6 joint_coulomb = Vec6::Zero();
  /// Joint speed over which the Coulomb friction is smoothed (tanh) [rad/s].
  double coulomb_width = 0.01;
  /// Sensing (needs control_rate > 0), per absolute link angle theta_1..theta_5: encoder
  /// counts per revolution, theta read as round((theta + n) / q) q, q = 2 pi / counts;
  /// 0 = exact [counts/rev].
  Vec5 encoder_counts = Vec5::Zero();
  /// The same resolution given in bits: 2^bits counts per revolution; 0 = not given (exclusive
  /// with encoder_counts per link) [bits].
  Vec5 encoder_bits = Vec5::Zero();
  /// Standard deviation of the additive angle noise n per link, before the encoder [rad].
  Vec5 noise_theta = Vec5::Zero();
  /// Standard deviation of the additive velocity noise per link (velocity = measured) [rad/s].
  Vec5 noise_theta_dot = Vec5::Zero();
  /// Where the controller's theta_dot comes from.
  SensedVelocity velocity = SensedVelocity::kMeasured;
  /// First-order filter of the differenced velocity, time constant [s]; 0 = none.
  double velocity_filter = 0.0;

  bool sampled() const { return control_rate > 0.0; }
  double period() const { return 1.0 / control_rate; }
  bool limited() const { return (torque_limit.array() > 0.0).any(); }
  bool actuator_dynamics() const { return actuator_lag > 0.0 || rate_limit > 0.0; }
  bool joint_friction() const {
    return (joint_viscous.array() != 0.0).any() || (joint_coulomb.array() != 0.0).any();
  }
  /// Counts per revolution of each link's encoder, from encoder_counts or encoder_bits (0 = exact).
  Vec5 encoder_resolution() const {
    Vec5 counts = encoder_counts;
    for (int i = 0; i < 5; ++i)
      if (encoder_bits[i] > 0.0) counts[i] = std::exp2(encoder_bits[i]);
    return counts;
  }
  /// True when the controller sees a measured state other than the true one (under sampling).
  bool sensing() const {
    return (encoder_resolution().array() > 0.0).any() || (noise_theta.array() > 0.0).any() ||
           (noise_theta_dot.array() > 0.0).any() || velocity == SensedVelocity::kDifference;
  }
  /// True when every effect is off: the run is the ideal continuous-time loop, bit for bit.
  bool ideal() const {
    return !sampled() && !limited() && !actuator_dynamics() && ground_mu == 0.0 && !joint_friction();
  }
};

/// The least encoder resolution a study may state [counts/rev]: 2^8.
inline constexpr double kMinEncoderCounts = 256.0;

/// The sensing keys given where they have no meaning (key relative to [implementation]), or
/// an empty message: every sensing key needs control_rate > 0, noise_theta_dot needs
/// velocity = "measured", velocity_filter needs velocity = "difference".
inline Problem sensing_problem(const ImplementationConfig& c) {
  const auto vec = [](const Vec5& v) {
    std::string s = "[";
    for (int i = 0; i < 5; ++i)
      s += (i ? ", " : "") + format_number(v[i]);
    return s + "]";
  };
  if (!c.sampled()) {
    const std::string why = "needs sampled-data control (implementation.control_rate > 0), got ";
    if ((c.encoder_counts.array() != 0.0).any()) return {"encoder_counts", why + vec(c.encoder_counts)};
    if ((c.encoder_bits.array() != 0.0).any()) return {"encoder_bits", why + vec(c.encoder_bits)};
    if ((c.noise_theta.array() != 0.0).any()) return {"noise_theta", why + vec(c.noise_theta)};
    if ((c.noise_theta_dot.array() != 0.0).any()) return {"noise_theta_dot", why + vec(c.noise_theta_dot)};
    if (c.velocity != SensedVelocity::kMeasured)
      return {"velocity", why + "\"" + to_string(c.velocity) + "\""};
    if (c.velocity_filter != 0.0) return {"velocity_filter", why + format_number(c.velocity_filter)};
  }
  for (int i = 0; i < 5; ++i) {
    if (c.encoder_counts[i] > 0.0 && c.encoder_bits[i] > 0.0)
      return {"encoder_bits",
              "give each link's resolution once, as encoder_counts or as encoder_bits, got both for "
              "theta_" +
                  std::to_string(i + 1)};
    // Fewer than 2^8 counts (a step of more than 1.4 degrees) is no encoder a robot would use;
    // most often the number of bits given as counts.
    if (c.encoder_counts[i] > 0.0 && c.encoder_counts[i] < kMinEncoderCounts)
      return {"encoder_counts", "below the plausible 256 counts per revolution (a step of " +
                                    format_number(360.0 / c.encoder_counts[i]) + " degrees), got " +
                                    vec(c.encoder_counts) +
                                    "; for a resolution in bits use encoder_bits = " + vec(c.encoder_counts)};
  }
  if (c.velocity == SensedVelocity::kDifference && (c.noise_theta_dot.array() != 0.0).any())
    return {"noise_theta_dot",
            "applies to velocity = \"measured\" only (the differenced velocity carries the "
            "angle noise), got " +
                vec(c.noise_theta_dot)};
  if (c.velocity == SensedVelocity::kMeasured && c.velocity_filter != 0.0)
    return {"velocity_filter",
            "applies to velocity = \"difference\" only, got " + format_number(c.velocity_filter)};
  return {};
}

/// [implementation] of a study file.
template <class Archive> void describe(Archive& a, ImplementationConfig& c) {
  a.field("control_rate", c.control_rate,
          {"Hz", "control rate f_c, zero-order hold in between; 0 = continuous-time law",
           range::closed(0.0, 1e6)});
  a.field(
      "delay", c.delay,
      {"periods", "computation delay in control periods (needs control_rate > 0)", range::closed(0.0, 10.0)});
  a.field("torque_limit", c.torque_limit,
          {"N m", "|tau| limit per actuator (rear ankle ... front ankle; rear ankle passive); 0 = unlimited",
           range::closed(0.0, 1e5)});
  a.field("actuator_lag", c.actuator_lag,
          {"s", "first-order actuator time constant (needs control_rate > 0); 0 = none",
           range::closed(0.0, 1.0)});
  a.field("rate_limit", c.rate_limit,
          {"N m/s", "largest |d tau/dt| per actuator (needs control_rate > 0); 0 = unlimited",
           range::closed(0.0, 1e9)});
  a.field("ground_mu", c.ground_mu,
          {"1", "available ground friction; |F_x| > mu F_y at a foot ends the sample (slip); 0 = unlimited",
           range::closed(0.0, 10.0)});
  a.field("joint_viscous", c.joint_viscous,
          {"N m s/rad", "plant-only viscous joint friction per joint (not modelled by the controller)",
           range::closed(0.0, 1e4)});
  a.field("joint_coulomb", c.joint_coulomb,
          {"N m", "plant-only Coulomb joint friction per joint, smoothed by tanh(q_dot / coulomb_width)",
           range::closed(0.0, 1e4)});
  a.field("coulomb_width", c.coulomb_width,
          {"rad/s", "joint speed of the tanh smoothing of the Coulomb friction", range::closed(1e-9, 1e3)});
  a.field("encoder_counts", c.encoder_counts,
          {"counts/rev",
           "encoder resolution per absolute link angle theta_1..theta_5, read to the nearest count (needs "
           "control_rate > 0; 0 or at least 256); 0 = exact",
           range::closed(0.0, 1e12)});
  a.field(
      "encoder_bits", c.encoder_bits,
      {"bits",
       "the same resolution in bits, 2^bits counts per revolution (exclusive with encoder_counts per link; "
       "needs control_rate > 0); 0 = not given",
       range::closed(0.0, 40.0)});
  a.field(
      "noise_theta", c.noise_theta,
      {"rad",
       "sd of the additive noise on each measured link angle, before the encoder (needs control_rate > 0)",
       range::closed(0.0, 1.0)});
  a.field("noise_theta_dot", c.noise_theta_dot,
          {"rad/s", "sd of the additive noise on each measured link velocity (velocity = \"measured\")",
           range::closed(0.0, 100.0)});
  a.choice("velocity", c.velocity, kSensedVelocityChoices,
           {"",
            "controller's theta_dot: measured (true + noise_theta_dot) or difference (backward difference of "
            "the measured angles between control instants); difference needs control_rate > 0"});
  a.field("velocity_filter", c.velocity_filter,
          {"s",
           "time constant of the first-order filter of the differenced velocity (velocity = \"difference\"); "
           "0 = none",
           range::closed(0.0, 1.0)});
  a.check("sensing keys need control_rate > 0 and apply to their velocity mode",
          [&c]() -> Problem { return sensing_problem(c); });
}

} // namespace bipedmc
