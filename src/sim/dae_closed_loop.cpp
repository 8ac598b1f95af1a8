#include "sim/dae_closed_loop.hpp"

#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"

namespace bipedmc {

void DaeClosedLoop::rhs(const DaeState& x, DaeState& dxdt, double t, ControllerWorkspace& ws) const {
  const Vec5 theta = Eigen::Map<const Vec5>(x.data() + kDaeTheta);
  const Vec5 theta_dot = Eigen::Map<const Vec5>(x.data() + kDaeThetaDot);
  const ControllerInput in{theta,
                           theta_dot,
                           task_coordinates(plant_.params, theta),
                           task_jacobian(plant_.params, theta) * theta_dot,
                           Eigen::Map<const Vec3>(x.data() + kDaeEint),
                           reference_.at(t)};
  ControllerOutput out;
  controller_.compute(in, ws, out);
  const KktSolution kkt = solve_kkt(plant_, theta, theta_dot, out.T);
  for (int i = 0; i < kNumLinks; ++i) {
    dxdt[kDaeTheta + i] = theta_dot[i];
    dxdt[kDaeThetaDot + i] = kkt.theta_ddot[i];
  }
  for (int i = 0; i < kNumCoords; ++i)
    dxdt[kDaeEint + i] = out.e[i];
}

DaeState DaeClosedLoop::consistent_state(const BipedModel& plant, const Vec3& p, const Vec3& p_dot) {
  const InverseKinematics ik = inverse_kinematics(plant.params, p);
  const Vec5 theta_dot = joint_velocity(task_jacobian(plant.params, ik.theta),
                                        constraint_jacobian(plant.params, ik.theta), p_dot);
  DaeState x{};
  for (int i = 0; i < kNumLinks; ++i) {
    x[kDaeTheta + i] = ik.theta[i];
    x[kDaeThetaDot + i] = theta_dot[i];
  }
  return x;
}

} // namespace bipedmc
