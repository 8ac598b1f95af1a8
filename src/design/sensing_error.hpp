// What the controller's sensing adds to the uncertainty of (20) (issue #29): encoder
// quantization, angle and velocity noise, and the differenced velocity's quantization, noise and
// lag, bounded per link and carried into the sliding dynamics.  The derivation is in
// src/design/README.md, "Sensing".
#pragma once

#include <string>

#include "base/types.hpp"
#include "config/campaign_study.hpp"

namespace bipedmc {

/// Bounds of the measurement error along the study's reference, on the nominal robot.
struct SensingErrorBound {
  bool sensing = false;      ///< the study's controller sees a measured state (implementation.sensing())
  Vec5 theta = Vec5::Zero(); ///< |theta_m - theta| <= q / 2 + 3 sd_theta [rad]
  /// |theta_dot_m - theta_dot| <= quantization + noise + lag [rad/s], and its three parts:
  Vec5 theta_dot = Vec5::Zero();
  Vec5 theta_dot_quantization = Vec5::Zero(); ///< differenced: g q f_c (g: the filter's noise gain)
  Vec5 theta_dot_noise = Vec5::Zero(); ///< measured: 3 sd_theta_dot; differenced: 3 g sqrt(2) sd_theta f_c
  Vec5 theta_dot_lag =
      Vec5::Zero();         ///< differenced: (h / 2 + T) max |theta_ddot| (difference and filter lag)
  double filter_gain = 1.0; ///< g = sqrt(a / (2 - a)), a = 1 - exp(-h / T) (1: no filter)
  Vec5 max_theta_ddot = Vec5::Zero(); ///< max |theta_ddot| along the reference [rad/s^2]
  Vec3 p = Vec3::Zero();              ///< |R| theta: error of (x_h, y_h, theta_3) [m, m, rad]
  Vec3 p_dot = Vec3::Zero();          ///< |R| theta_dot [m/s, m/s, rad/s]
  /// Error of the sliding variable the controller computes, s = e_dot + 2 Lambda e (+ Lambda^2
  /// int e, not bounded: the integral averages noise): p_dot + 2 Lambda p [m/s, m/s, rad/s].
  Vec3 s = Vec3::Zero();
  /// What the sensing adds to the s-space disturbance of (20): the error of u of (15),
  /// 2 Lambda p_dot + Lambda^2 p, plus the velocity term of (16), max |B_hat| p_dot [m/s^2, rad/s^2].
  Vec3 disturbance = Vec3::Zero();
  // The nominal robot along the reference, which the bounds are evaluated with.
  Mat35 R_max = Mat35::Zero(); ///< max |R| = max |dp/dtheta|
  Mat3 B_max = Mat3::Zero();   ///< max |B| of the velocity term of (16)
};

/// The bounds for `study`'s implementation and controller, with the kinematics and velocity
/// terms of the nominal robot at `reference_points` times of the reference.  All zero when the
/// controller sees the true state.
SensingErrorBound sensing_error_bound(const CampaignStudy& study, int reference_points);

/// Why the controller cannot resolve its own boundary layer (some s_i error >= epsilon_i), and
/// the rate, resolution or filter that would do; "" when s_i < epsilon_i for every coordinate.
std::string boundary_layer_problem(const SensingErrorBound& b, const CampaignStudy& study);

} // namespace bipedmc
