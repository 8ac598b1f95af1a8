#include "sim/closed_loop.hpp"

#include <array>
#include <cmath>
#include <sstream>

#include "model/actuation.hpp"

namespace bipedmc {

namespace {
Eigen::Map<const Vec3> block(const State& x, int offset) {
  return Eigen::Map<const Vec3>(x.data() + offset);
}

/// Names of the state's components, for the message of a non-finite one.
constexpr std::array<const char*, kStateSize> kStateNames = {
    "x_h", "y_h", "theta_3", "x_h_dot", "y_h_dot", "theta_3_dot", "int_e_x_h", "int_e_y_h", "int_e_theta_3"};
} // namespace

void throw_non_finite(const char* quantity, double t) {
  std::ostringstream msg;
  msg << "non-finite " << quantity << " at t = " << t << " s";
  throw SimulationFailure(SimStatus::kNumerical, msg.str());
}

void ClosedLoop::configuration(const State& x, double t, LoopWorkspace& ws) const {
  LoopSnapshot& s = ws.snap;
  // A non-finite value ends the sample as `numerical` where it first appears (a stage state
  // of the stepper, the torque, the acceleration), never as a NaN carried into the outputs.
  for (int i = 0; i < kStateSize; ++i) {
    if (!std::isfinite(x[i])) throw_non_finite(kStateNames[i], t);
  }
  s.p = block(x, kStateP);
  s.p_dot = block(x, kStatePdot);
  const InverseKinematics ik = inverse_kinematics(plant_.params, s.p);
  if (ik.status != KinematicStatus::kOk) {
    std::ostringstream msg;
    msg << "t = " << t << " s, p = (" << s.p.transpose() << "): " << to_string(ik.status);
    throw SimulationFailure(
        ik.status == KinematicStatus::kSingular ? SimStatus::kSingular : SimStatus::kUnreachable, msg.str());
  }
  s.theta = ik.theta;
  const LinkTrig trig = link_trig(s.theta);
  const Mat35 R = task_jacobian(plant_.params, trig);
  const Mat25 J = constraint_jacobian(plant_.params, trig);
  s.theta_dot = joint_velocity(R, J, s.p_dot);
  s.ref = reference_.at(t);
}

void ClosedLoop::control(const State& x, double t, LoopWorkspace& ws) const {
  configuration(x, t, ws);
  LoopSnapshot& s = ws.snap;
  const ControllerInput in{s.theta, s.theta_dot, s.p, s.p_dot, block(x, kStateEint), s.ref};
  controller_.compute(in, ws.controller, s.control);
  if (!s.control.T.allFinite()) throw_non_finite("controller torque T", t);
}

void ClosedLoop::evaluate(const State& x, double t, LoopWorkspace& ws, bool with_controller) const {
  LoopSnapshot& s = ws.snap;
  if (with_controller || ws.hold == nullptr) {
    control(x, t, ws);
  } else {
    configuration(x, t, ws);
  }
  const ImplementationConfig* impl = implementation_;
  s.has_tau_act = ws.hold != nullptr || (impl != nullptr && impl->limited());
  if (ws.hold != nullptr) {
    s.tau_act = ws.hold->output(t);
    s.T_act = generalized_from_actuator(s.tau_act);
  } else if (s.has_tau_act) {
    s.tau_act = saturate(actuator_from_generalized(s.control.T), impl->torque_limit);
    s.T_act = generalized_from_actuator(s.tau_act);
  } else {
    s.T_act = s.control.T;
  }
  s.T_plant = s.T_act;
  if (impl != nullptr && impl->joint_friction()) s.T_plant += joint_friction_torque(*impl, s.theta_dot);

  evaluate_reduced_dynamics(plant_, s.theta, s.theta_dot, ws.plant);
  s.p_ddot = reduced_acceleration(ws.plant, s.p_dot, s.T_plant);
  if (!s.p_ddot.allFinite()) throw_non_finite("plant acceleration p_ddot", t);
}

Vec5 joint_friction_torque(const ImplementationConfig& c, const Vec5& theta_dot) {
  // q_dot = A theta_dot (model/actuation.hpp); the passive rear ankle has friction too.
  const Vec6 q_dot = joint_rates(theta_dot);
  Vec6 tau;
  for (int i = 0; i < kNumActuators; ++i)
    tau[i] = -c.joint_viscous[i] * q_dot[i] - c.joint_coulomb[i] * std::tanh(q_dot[i] / c.coulomb_width);
  return generalized_from_actuator(tau);
}

void ClosedLoop::rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const {
  // Under sampled-data control the integral of e is a discrete controller state, updated at
  // the control instants only (sim/simulate.cpp): constant in between.
  const bool held = ws.hold != nullptr;
  evaluate(x, t, ws, !held);
  const LoopSnapshot& s = ws.snap;
  for (int i = 0; i < kNumCoords; ++i) {
    dxdt[kStateP + i] = s.p_dot[i];
    dxdt[kStatePdot + i] = s.p_ddot[i];
    dxdt[kStateEint + i] = held ? 0.0 : s.control.e[i];
  }
}

} // namespace bipedmc
