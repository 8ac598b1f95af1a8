#include "sim/fused_hold.hpp"

#include <cmath>

#include "model/actuation.hpp"

namespace bipedmc {

FusedHoldPlant::FusedHoldPlant(const ClosedLoop& reference)
    : reference_(reference), plant_(fused::side_of(reference.plant())), L_(reference.plant().params.L),
      friction_(reference.implementation() != nullptr && reference.implementation()->joint_friction()
                    ? reference.implementation()
                    : nullptr) {}

void FusedHoldPlant::rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const {
  if (ws.hold != nullptr && fused_rhs(x, dxdt, t, *ws.hold)) return;
  reference_.rhs(x, dxdt, t, ws);
}

bool FusedHoldPlant::fused_rhs(const State& x, State& dxdt, double t, const ActuatorSegment& hold) const {
  HoldPoint pt;
  if (!fused_point(x, t, hold, pt)) return false;
  // p' = p_dot, p_dot' = p_ddot of (13); the integral of e is a discrete controller state,
  // updated at the control instants only (src/sim/implementation.md): constant in between.
  for (int i = 0; i < kNumCoords; ++i) {
    dxdt[kStateP + i] = x[kStatePdot + i];
    dxdt[kStatePdot + i] = pt.p_ddot[i];
    dxdt[kStateEint + i] = 0.0;
  }
  return true;
}

bool FusedHoldPlant::fused_point(const State& x, double t, const ActuatorSegment& hold, HoldPoint& pt) const {
  for (double v : x) {
    if (!std::isfinite(v)) return false;
  }
  const Vec3 p(x[kStateP], x[kStateP + 1], x[kStateP + 2]);
  const Vec3 p_dot(x[kStatePdot], x[kStatePdot + 1], x[kStatePdot + 2]);
  const Vec5& l = plant_.l;

  // Inverse kinematics, algebraic (fused_closed_loop.md, section 2), with the reference's
  // reachability and straight-knee tests (margin 0): a rejected state is the reference's to
  // report (statuses unreachable, singular).
  fused::Trig& tr = pt.tr;
  if (!fused::algebraic_ik(l, L_, p, tr)) return false;
  // Joint rates (8).
  const Vec5& w = pt.w = fused::joint_velocity_of(l, tr, p_dot);
  for (int i = 0; i < kNumLinks; ++i)
    pt.w2[i] = w[i] * w[i];

  // The actuators' output at t: the held command through the lag and the rate limit, solved
  // exactly since the last command change (ActuatorSegment::output), mapped to the generalized
  // torque T_act = A^T tau (model/actuation.hpp); the plant sees T_act + T_f with the joint
  // friction T_f = A^T (-b q_dot - F_c tanh(q_dot / w)), q_dot = A theta_dot (src/sim/implementation.md).
  pt.tau_act = hold.output(t);
  pt.T_act = generalized_from_actuator(pt.tau_act);
  pt.T_plant = pt.T_act;
  if (friction_ != nullptr) pt.T_plant += joint_friction_torque(*friction_, w);
  if (!pt.T_plant.allFinite()) return false;

  // The plant's acceleration through the Schur complement of the constraint (section 3).
  return fused::constrained_acceleration(plant_, tr, pt.w2, pt.T_plant, pt.plant, pt.h, pt.J_dot_w, pt.lambda,
                                         pt.theta_ddot, pt.p_ddot);
}

} // namespace bipedmc
