// DSP dynamics under the holonomic constraints (1): reduced form (10)-(13) and the KKT form of (2).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "model/biped_model.hpp"

namespace bipedmc {

/// Everything the reduced dynamics (13) needs at one state (theta, theta_dot).
/// Fixed-size members only: evaluating it allocates nothing.  Used both by the plant
/// (true model) and by the controller (estimated model, the paper's "hat" quantities).
struct ReducedDynamics {
  Mat5 D;                           ///< inertia matrix (A1) [kg m^2]
  Vec5 h;                           ///< H(theta, theta_dot) theta_dot + G(theta), the paper's "H" [N m]
  Mat35 R;                          ///< dp/dtheta
  Mat25 J;                          ///< dPhi/dtheta
  Mat35 Rdot;                       ///< dR/dt
  Mat25 Jdot;                       ///< dJ/dt
  Mat3 Sa11;                        ///< top-left block of S_a = [Rdot; Jdot] [R; J]^-1, (11) [1/s]
  Eigen::Matrix<double, 2, 3> Sa21; ///< bottom-left block of S_a [1/s]
  Mat35 Sb1;                        ///< R D^-1 [1/(kg m)], [1/(kg m^2)] for the trunk row
  Mat25 Sb2;                        ///< J D^-1
  Eigen::Matrix<double, 3, 2> Sc1;  ///< R D^-1 J^T
  Mat2 Sc2;                         ///< J D^-1 J^T, symmetric positive definite [1/kg]
  Mat3 B;                           ///< B = S_a11 - S_c1 S_c2^-1 S_a21, (13) [1/s]
  Mat35 C;                          ///< C = S_b1 - S_c1 S_c2^-1 S_b2, (13)
  Eigen::LLT<Mat5> D_llt;           ///< Cholesky factor of D (D is SPD: never inverted)
  Eigen::LLT<Mat2> Sc2_llt;         ///< Cholesky factor of S_c2
};

/// Fills `out` at (theta, theta_dot) for `model`.  (10)-(13).
void evaluate_reduced_dynamics(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot,
                               ReducedDynamics& out);

/// p_ddot = B p_dot + C (T - H), (13).
Vec3 reduced_acceleration(const ReducedDynamics& rd, const Vec3& p_dot, const Vec5& T);
/// lambda = -S_c2^-1 (S_a21 p_dot + S_b2 (T - H)), from (12b): the ground's force on the
/// front foot tip (x forward, y up) [N].
Vec2 constraint_force(const ReducedDynamics& rd, const Vec3& p_dot, const Vec5& T);
/// theta_ddot from (9): [R; J] theta_ddot = [p_ddot; 0] - [Rdot; Jdot] theta_dot.
Vec5 joint_acceleration(const ReducedDynamics& rd, const Vec5& theta_dot, const Vec3& p_ddot);
/// theta_dot from (8): [R; J] theta_dot = [p_dot; 0].
Vec5 joint_velocity(const Mat35& R, const Mat25& J, const Vec3& p_dot);

/// Solution of the constrained equations (2) as one saddle-point (KKT) system:
///   [ D  -J^T ] [theta_ddot]   [ T - H             ]
///   [ J   0   ] [ lambda   ] = [ -Jdot theta_dot   ]
struct KktSolution {
  Vec5 theta_ddot; ///< [rad/s^2]
  Vec2 lambda;     ///< ground force on the front foot tip [N]
};
KktSolution solve_kkt(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot, const Vec5& T);

} // namespace bipedmc
