// Torque distribution in the null space of C_hat (src/control/README.md, "Torque
// distribution in the null space").  C_hat is 3x5: every T with
//   C_hat (T - H_hat) = p_ddot_cmd - B_hat p_dot                                (13)
// gives the estimated model the same acceleration p_ddot_cmd; the two remaining directions
// only move the ground reactions between the feet.  The paper's choice (16)-(18) is the
// pseudo-inverse; the others minimise the actuator torques, or the required friction.
#pragma once

#include "control/controller_config.hpp"
#include "model/biped_model.hpp"
#include "model/constrained_dynamics.hpp"

namespace bipedmc {

/// P with T = P tau_a, tau_a = (tau_rk, tau_rh, tau_fh, tau_fk, tau_fa) the five actuated
/// joints (the rear ankle is passive).  Constant and invertible (src/model/actuation.hpp).
Mat5 actuated_to_generalized();

/// The ground force on the front foot as an affine map of T, from (12b):
///   lambda = lambda_0 - G T,  G = S_c2^-1 S_b2,  lambda_0 = -S_c2^-1 (S_a21 p_dot - S_b2 H) [N].
struct FrontForceMap {
  Vec2 lambda_0; ///< [N]
  Mat25 G;       ///< [1/m]
};
FrontForceMap front_force_map(const ReducedDynamics& rd, const Vec3& p_dot);

/// Total ground force F_rear + F_front = M (a_com - g_vec) that the acceleration p_ddot
/// requires (whole-body momentum balance; does not depend on the torque distribution) [N].
Vec2 total_ground_force(const BipedModel& model, const ReducedDynamics& rd, const Vec5& theta,
                        const Vec5& theta_dot, const Vec3& p_ddot);

/// What one distribution decided (for the record and the tests).
struct DistributionInfo {
  Vec2 F_total = Vec2::Zero(); ///< total ground force the motion needs (model of the controller) [N]
  Vec2 lambda = Vec2::Zero();  ///< planned front foot force [N]
  double load_share = 0.0;     ///< lambda_y / F_total_y, the front foot's share of the normal load
  bool share_clamped = false;  ///< the min_load_share bound was active
};

/// The torque T that gives the model `rd` (evaluated at theta, theta_dot) the acceleration
/// p_ddot_cmd, chosen by `distribution`:
///  * kPseudoInverse:     T = H + C^- (p_ddot_cmd - B p_dot), least ||T - H|| (the paper);
///  * kMinActuatorTorque: least ||tau_a||, with each foot's normal force >= min_load_share F_y;
///  * kFrictionOptimal:   front force parallel to F_total, so both feet need exactly the
///    friction ratio |F_x|/F_y of the total force (the CoM bound, the least possible), with
///    the load share in [min_load_share, 1 - min_load_share] and, among those, least ||tau_a||.
/// Falls back to the pseudo-inverse when F_total_y <= 0 (no distribution keeps contact).
/// Fixed-size linear algebra only: allocation-free.
Vec5 distribute_torque(TorqueDistribution distribution, double min_load_share, const BipedModel& model,
                       const ReducedDynamics& rd, const Vec5& theta, const Vec5& theta_dot, const Vec3& p_dot,
                       const Vec3& p_ddot_cmd, DistributionInfo* info = nullptr);

/// The same choice from the model's quantities at the state, already evaluated: C and H of
/// (13), B p_dot, the total ground force F = total_ground_force(..) and the front force map.
/// distribute_torque above is this with them taken from `rd`; the fused closed loop
/// (sim/fused_closed_loop.hpp) computes them without forming B.
Vec5 distribute_torque(TorqueDistribution distribution, double min_load_share, const Mat35& C, const Vec5& h,
                       const Vec3& B_p_dot, const Vec3& p_ddot_cmd, const Vec2& F, const FrontForceMap& front,
                       DistributionInfo* info = nullptr);

} // namespace bipedmc
