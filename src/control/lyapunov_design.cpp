#include "control/lyapunov_design.hpp"

#include <cmath>
#include <sstream>

#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"

namespace bipedmc {

Vec3 sliding_condition_nu(const Mat35& C_hat, const ControllerConfig& config) {
  const Vec3 C_eta = C_hat.cwiseAbs() * config.eta;
  Vec3 nu;
  for (int i = 0; i < kNumCoords; ++i)
    nu[i] = C_eta[i] / (config.k_min * (C_eta[i] + config.sigma[i]));
  return nu;
}

bool nu_at_reference_point(const BipedModel& estimate, const ControllerConfig& config,
                           const ReferencePoint& r, double t, Reach reach, ReducedDynamics& rd, Vec3& nu) {
  const InverseKinematics ik = inverse_kinematics(estimate.params, r.p);
  if (ik.status != KinematicStatus::kOk) {
    if (reach == Reach::kSkipUnreachable) return false;
    std::ostringstream msg;
    msg << "reference at t = " << t << " s is not reachable by the estimated model: " << to_string(ik.status);
    throw DesignError(DesignError::Kind::kUnreachable, msg.str());
  }
  const Vec5 theta_dot = joint_velocity(task_jacobian(estimate.params, ik.theta),
                                        constraint_jacobian(estimate.params, ik.theta), r.p_dot);
  evaluate_reduced_dynamics(estimate, ik.theta, theta_dot, rd);
  nu = sliding_condition_nu(rd.C, config);
  return true;
}

Vec3 max_nu_along_reference(const BipedModel& estimate, const ControllerConfig& config,
                            const DspReference& reference, int n_points, Reach reach) {
  Vec3 nu_max = Vec3::Zero();
  ReducedDynamics rd;
  Vec3 nu;
  for (int k = 0; k < n_points; ++k) {
    const double t = reference.duration() * k / (n_points - 1);
    if (nu_at_reference_point(estimate, config, reference.at(t), t, reach, rd, nu))
      nu_max = nu_max.cwiseMax(nu);
  }
  return nu_max;
}

Vec3 alpha_from_nu(const Vec3& nu, const Vec3& epsilon, double safety) {
  Vec3 alpha;
  for (int i = 0; i < kNumCoords; ++i) {
    if (!(nu[i] < 1.0)) {
      std::ostringstream msg;
      msg << "sliding condition (20) cannot hold for coordinate " << i << ": nu = " << nu[i]
          << " >= 1; increase sigma or k_min";
      throw DesignError(DesignError::Kind::kInfeasible, msg.str());
    }
    alpha[i] = safety * std::log((1.0 + nu[i]) / (1.0 - nu[i])) / (2.0 * epsilon[i]);
  }
  return alpha;
}

} // namespace bipedmc
