// Ground reactions at both feet and the friction they require.
#pragma once

#include "model/biped_model.hpp"

namespace bipedmc {

/// Jacobian of the whole-body centre of mass, d r_com / d theta (2x5).
Mat25 com_jacobian(const BipedModel& model, const Vec5& theta);
/// Acceleration of the whole-body centre of mass [m/s^2].
Vec2 com_acceleration(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot,
                      const Vec5& theta_ddot);

/// Ground reaction on the rear foot from the whole-body momentum balance
///   F_rear + F_front + M g_vec = M a_com,  g_vec = (0, -g),
/// with F_front = lambda [N].  The passive rear ankle and the front ankle torque carry no force.
Vec2 rear_ground_reaction(const BipedModel& model, const Vec2& a_com, const Vec2& lambda);

/// |F_x| / F_y of one foot; +infinity when F_y <= 0 (the foot would lift off).
double friction_ratio(const Vec2& F);

} // namespace bipedmc
