// Forward and inverse kinematics of the five-link biped in the DSP, eqs. (1), (3)-(9).
#pragma once

#include <cmath>

#include "model/biped_model.hpp"

namespace bipedmc {

/// Unit vector of a link at absolute angle theta: u = (sin theta, cos theta).
inline Vec2 link_direction(double theta) {
  return Vec2(std::sin(theta), std::cos(theta));
}

/// sin and cos of every link angle, computed once per configuration and shared by every
/// function below that needs them (the trigonometry dominates an evaluation otherwise).
struct LinkTrig {
  Vec5 s; ///< sin(theta_i)
  Vec5 c; ///< cos(theta_i)
};
LinkTrig link_trig(const Vec5& theta);

/// Hip position (x_h, y_h) = l_1 u_1 + l_2 u_2, the first two rows of (3) [m].
Vec2 hip_position(const BipedParams& params, const Vec5& theta);
/// Front foot tip (x_e, y_e) reached through the open chain [m].
Vec2 front_foot_position(const BipedParams& params, const Vec5& theta);
/// Positions of the rear knee, hip, torso tip, front knee, front foot tip [m] (columns).
Eigen::Matrix<double, 2, 5> joint_positions(const BipedParams& params, const Vec5& theta);
/// Centre of mass of every link, columns indexed by `Link` [m].
Eigen::Matrix<double, 2, 5> link_com_positions(const BipedParams& params, const Vec5& theta);
/// Whole-body centre of mass [m].
Vec2 com_position(const BipedParams& params, const Vec5& theta);

/// p(theta) of (3): hip position and trunk angle.
Vec3 task_coordinates(const BipedParams& params, const Vec5& theta);
/// Constraint (1): Phi = (x_e - L, y_e), zero in the DSP [m].
Vec2 constraint_residual(const BipedParams& params, const Vec5& theta);

/// R = dp/dtheta (3x5), (4).
Mat35 task_jacobian(const BipedParams& params, const Vec5& theta);
Mat35 task_jacobian(const BipedParams& params, const LinkTrig& trig);
/// dR/dt (3x5) at (theta, theta_dot), (5).
Mat35 task_jacobian_dot(const BipedParams& params, const Vec5& theta, const Vec5& theta_dot);
Mat35 task_jacobian_dot(const BipedParams& params, const LinkTrig& trig, const Vec5& theta_dot);
/// J = dPhi/dtheta (2x5), (6).
Mat25 constraint_jacobian(const BipedParams& params, const Vec5& theta);
Mat25 constraint_jacobian(const BipedParams& params, const LinkTrig& trig);
/// dJ/dt (2x5), (7).
Mat25 constraint_jacobian_dot(const BipedParams& params, const Vec5& theta, const Vec5& theta_dot);
Mat25 constraint_jacobian_dot(const BipedParams& params, const LinkTrig& trig, const Vec5& theta_dot);

/// W = [R; J] of (8)-(9).  det W = l1 l2 sin(th1 - th2) * l4 l5 sin(th4 - th5) (src/model/README.md).
Mat5 stacked_jacobian(const Mat35& R, const Mat25& J);

/// Outcome of the closed-form inverse kinematics.
enum class KinematicStatus : int {
  kOk = 0,
  kRearLegUnreachable = 1,  ///< hip farther from the rear foot than l1 + l2 (or closer than |l1 - l2|)
  kFrontLegUnreachable = 2, ///< front foot farther from the hip than l4 + l5 (or closer than |l4 - l5|)
  kSingular = 3,            ///< a knee (numerically) straight: [R; J] loses rank
};
const char* to_string(KinematicStatus status);

/// Smallest |sin(knee angle)| accepted before a configuration counts as singular.
inline constexpr double kMinKneeSine = 1e-2; // knee flexion below 0.57 deg

struct InverseKinematics {
  Vec5 theta = Vec5::Zero();
  KinematicStatus status = KinematicStatus::kOk;
  double rear_reach = 0.0;  ///< |hip| / (l1 + l2), < 1 when reachable
  double front_reach = 0.0; ///< |foot - hip| / (l4 + l5)
};

/// Closed-form inverse kinematics of p = (x_h, y_h, theta_3) with both feet on the
/// ground (rear tip at the origin, front tip at (L, 0)) and both knees bent forward
/// (the knee lies ahead of the line from hip to foot), see src/model/README.md.
InverseKinematics inverse_kinematics(const BipedParams& params, const Vec3& p);

} // namespace bipedmc
