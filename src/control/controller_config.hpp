// Settings of the sliding mode controller (14)-(18) and of its Lyapunov design (20)-(21).
// Units are SI (m, kg, s, N, N m, rad).
#pragma once

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// Switching function of the sliding mode controller.
enum class Switching {
  kTanh, ///< (18), smooth
  kSign, ///< (17), discontinuous
};
inline constexpr Choices<Switching, 2> kSwitchingChoices = {
    {{"tanh", Switching::kTanh}, {"sign", Switching::kSign}}};
inline const char* to_string(Switching s) {
  return choice_name(kSwitchingChoices, s);
}

/// How the controller chooses, among all torques T with the same C_hat (T - H_hat), the one it
/// applies.  C_hat is 3x5, so two torque directions (its null space) leave the motion of the
/// estimated model unchanged and only shift the ground reactions between the feet
/// (src/control/README.md, "Torque distribution in the null space").
enum class TorqueDistribution {
  kPseudoInverse,    ///< the paper's C_hat^- = C_hat^T (C_hat C_hat^T)^-1: least ||T - H_hat||
  kFrictionOptimal,  ///< both feet at the friction ratio of the total ground force (the CoM bound)
  kMinActuatorTorque ///< least ||tau|| of the physical actuator torques
};
inline constexpr Choices<TorqueDistribution, 3> kTorqueDistributionChoices = {
    {{"pseudo_inverse", TorqueDistribution::kPseudoInverse},
     {"friction_optimal", TorqueDistribution::kFrictionOptimal},
     {"min_actuator_torque", TorqueDistribution::kMinActuatorTorque}}};
inline const char* to_string(TorqueDistribution d) {
  return choice_name(kTorqueDistributionChoices, d);
}

/// Initial value of the controller state int e of (14), s = e_dot + 2 Lambda e + Lambda^2 int e.
enum class IntegralStart {
  /// The paper's: int e(0) = 0, so s(0) = e_dot(0) + 2 Lambda e(0): an initial error starts a
  /// reaching phase outside the boundary layer.
  kZero,
  /// int e(0) = -(e_dot(0) + 2 Lambda e(0)) / Lambda^2, so s(0) = 0: integral sliding mode, the
  /// motion starts on the sliding surface (no reaching phase; src/control/README.md).
  kSliding,
};
inline constexpr Choices<IntegralStart, 2> kIntegralStartChoices = {
    {{"zero", IntegralStart::kZero}, {"sliding", IntegralStart::kSliding}}};
inline const char* to_string(IntegralStart s) {
  return choice_name(kIntegralStartChoices, s);
}

/// Gains of the sliding mode controller (14)-(18) and of its Lyapunov design (20)-(21).
/// Consistent reading of the paper's indices (src/control/README.md):
///  eta (5) bounds the torque-space uncertainty |Delta_D,k| <= eta_k, sigma (3) is a margin
///  in the sliding-variable space, alpha (3) the tanh slope, epsilon (3) the boundary layer.
struct ControllerConfig {
  Vec3 Lambda = Vec3::Constant(30.0); ///< diagonal of Lambda [1/s]; K_d = 2 Lambda, K_p = Lambda^2
  Vec3 alpha = Vec3::Constant(100.0); ///< tanh slopes [s/m] (x_h, y_h), [s/rad] (theta_3)
  Vec3 sigma = Vec3(5.0, 5.0, 20.0);  ///< robustness margin [m/s^2] (x_h, y_h), [rad/s^2] (theta_3)
  Vec5 eta = (Vec5() << 60.0, 20.0, 30.0, 10.0, 10.0).finished(); ///< torque-space bound [N m]
  Vec3 epsilon = Vec3(0.02, 0.02, 0.05);                          ///< boundary-layer widths [m/s], [rad/s]
  double k_min = 0.9; ///< lower bound K_min of C Chat^- used in (20) [-]
  Switching switching = Switching::kTanh;
  bool alpha_from_epsilon = false; ///< choose alpha through (21) from epsilon
  double alpha_safety = 1.1;       ///< alpha = alpha_safety * (21)'s bound, > 1
  TorqueDistribution distribution = TorqueDistribution::kPseudoInverse;
  /// Smallest share of the total normal ground force each foot must carry under the
  /// friction-optimal and min-actuator-torque distributions, in (0, 0.5): both planned normal
  /// forces stay > 0 [-].
  double min_load_share = 0.05;
  IntegralStart integral_start = IntegralStart::kZero; ///< int e(0) of (14)
};

/// int e(0) of (14) for the initial errors e(0) = p_error, e_dot(0) = p_dot_error: 0 (the
/// paper's), or with `kSliding` the value that makes s(0) = 0 [m s, m s, rad s].  Exactly +0 for
/// zero errors, so that a run without initial error is the paper's law bit for bit.
inline Vec3 initial_error_integral(const ControllerConfig& c, const Vec3& p_error, const Vec3& p_dot_error) {
  Vec3 out = Vec3::Zero();
  if (c.integral_start != IntegralStart::kSliding) return out;
  for (int i = 0; i < 3; ++i) {
    const double s0 = p_dot_error[i] + 2.0 * c.Lambda[i] * p_error[i];
    out[i] = s0 == 0.0 ? 0.0 : -s0 / (c.Lambda[i] * c.Lambda[i]);
  }
  return out;
}

/// [controller] of a study file.
template <class Archive> void describe(Archive& a, ControllerConfig& c) {
  a.field("Lambda", c.Lambda,
          {"1/s", "diagonal of Lambda (14); K_d = 2 Lambda, K_p = Lambda^2", range::left_open(0.0, 1e3)});
  a.field("alpha", c.alpha, {"s/m, s/m, s/rad", "tanh slopes (18)", range::left_open(0.0, 1e6)});
  a.field(
      "sigma", c.sigma,
      {"m/s^2, m/s^2, rad/s^2", "robustness margin in the sliding-variable space", range::closed(0.0, 1e4)});
  a.field("eta", c.eta,
          {"N m", "torque-space uncertainty bound |Delta_D,k| <= eta_k", range::closed(0.0, 1e4)});
  a.field("epsilon", c.epsilon, {"m/s, m/s, rad/s", "boundary-layer widths", range::closed(1e-6, 10.0)});
  a.field("k_min", c.k_min,
          {"1", "lower bound K_min of C C_hat^- used in (20)", Interval{0.0, 2.0, true, false}});
  a.choice("switching", c.switching, kSwitchingChoices,
           {"", "switching function: tanh (18), smooth, or sign (17)"});
  a.field("alpha_from_epsilon", c.alpha_from_epsilon, {"", "choose alpha through (21) from epsilon"});
  a.field("alpha_safety", c.alpha_safety,
          {"1", "alpha = alpha_safety * (21)'s bound", range::left_open(1.0, 100.0)});
  a.choice("distribution", c.distribution, kTorqueDistributionChoices,
           {"", "torque distribution in the null space of C_hat (src/control/README.md)"});
  a.field("min_load_share", c.min_load_share,
          {"1", "least share of the normal ground force per foot (friction_optimal, min_actuator_torque)",
           Interval{0.0, 0.5, true, true}});
  a.choice("integral_start", c.integral_start, kIntegralStartChoices,
           {"",
            "int e(0) of (14): zero (the paper's: s(0) = e_dot(0) + 2 Lambda e(0), a reaching phase under "
            "an initial error) or sliding (int e(0) = -(e_dot(0) + 2 Lambda e(0)) / Lambda^2: s(0) = 0)"});
}

} // namespace bipedmc
