// Unconstrained open-chain dynamics of (2a): D(theta) theta_ddot + H(theta, theta_dot) theta_dot + G(theta).
#pragma once

#include "model/biped_model.hpp"
#include "model/kinematics.hpp"

namespace bipedmc {

/// D_ij = p_ij cos(theta_i - theta_j), (A1) [kg m^2].  Symmetric positive definite.
Mat5 mass_matrix(const BipedModel& model, const Vec5& theta);
/// The same from precomputed sin/cos: cos(th_i - th_j) = c_i c_j + s_i s_j.
Mat5 mass_matrix(const BipedModel& model, const LinkTrig& trig);
/// H_ij = p_ij sin(theta_i - theta_j) theta_dot_j, (A2) [kg m^2 / s].
Mat5 coriolis_matrix(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot);
/// G_i = dV/dtheta_i = -g_i sin(theta_i) [N m].  (A3) prints +g_i sin(theta_i); with the
/// convention (3) (y = l cos theta) the potential V = sum m g y gives the minus sign,
/// which tests/test_dynamics.cpp confirms by energy conservation (src/model/README.md).
Vec5 gravity_vector(const BipedModel& model, const Vec5& theta);
/// The paper's shorthand "H" after (2): H(theta, theta_dot) theta_dot + G(theta) [N m].
Vec5 bias_forces(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot);
/// The same from precomputed sin/cos: sin(th_i - th_j) = s_i c_j - c_i s_j.
Vec5 bias_forces(const BipedModel& model, const LinkTrig& trig, const Vec5& theta_dot);

/// Kinetic energy 1/2 theta_dot^T D theta_dot [J].
double kinetic_energy(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot);
/// Potential energy sum_i m_i g y_i with y measured from the rear foot tip [J].
double potential_energy(const BipedModel& model, const Vec5& theta);

} // namespace bipedmc
