// Map between the generalized torques T of (2), conjugate to the absolute angles theta,
// and the physical actuator torques tau, conjugate to the anatomical joint angles q.
#pragma once

#include "base/types.hpp"

namespace bipedmc {

// Joint angles (distal minus proximal link, the torso is the root, the feet are fixed to
// the ground and have angle 0):
//   q_ra = -th1, q_rk = th1 - th2, q_rh = th2 - th3, q_fh = th4 - th3, q_fk = th5 - th4, q_fa = -th5.
// Power balance tau . q_dot = T . theta_dot gives T = A^T tau with A = dq/dtheta:
//   T1 = -tau_ra + tau_rk,   T2 = -tau_rk + tau_rh,   T3 = -tau_rh - tau_fh,
//   T4 =  tau_fh - tau_fk,   T5 =  tau_fk - tau_fa.
// With the rear ankle passive (tau_ra = 0) the remaining 5x5 map is invertible:
// every T is produced by exactly one set of actuator torques.

/// T = A^T tau [N m].
Vec5 generalized_from_actuator(const Vec6& tau);
/// q_dot = A theta_dot: the joint rates of the six actuated (and passive) joints [rad/s].
Vec6 joint_rates(const Vec5& theta_dot);
/// tau with tau_ra = 0 exactly [N m]; inverse of generalized_from_actuator on that subspace.
Vec6 actuator_from_generalized(const Vec5& T);

} // namespace bipedmc
