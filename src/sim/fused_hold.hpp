// The plant alone between two control instants of the sampled-data loop, fused into one pass
// (issue #33, item 1; the maths in src/sim/fused_closed_loop.md, section 8).  Under
// zero-order hold the controller is evaluated only at the control instants; in between the
// integrated system is the plant (13) under the actuators' output (held, lagged, rate
// limited: sim/actuator.hpp) plus the plant-only joint friction.  This path computes that
// derivative from the fused model's algebraic inverse kinematics (one sincos, four square
// roots) and the Schur complement of the constraint (fused::constrained_acceleration), without
// the controller's model.  ClosedLoop::rhs with LoopWorkspace::hold set stays the reference:
// tests/test_fused_hold.cpp checks this path against it for every implementation effect.
#pragma once

#include "model/biped_model.hpp"
#include "sim/actuator.hpp"
#include "sim/closed_loop.hpp"
#include "sim/fused_model.hpp"

namespace bipedmc {

/// What the fused hold evaluation at one state computes on its way to dx/dt.
struct HoldPoint {
  fused::Trig tr;           ///< sines and cosines of the link angles and their differences
  Vec5 w, w2;               ///< theta_dot of (8) [rad/s] and its squares
  Vec6 tau_act;             ///< the actuators' output at t (sim/actuator.hpp) [N m]
  Vec5 T_act;               ///< its generalized torque [N m]
  Vec5 T_plant;             ///< T_act plus the plant-only joint friction [N m]
  fused::InputMatrix plant; ///< the plant's D = L L^T, Ybar, S_c2 (factor only)
  Vec5 h;                   ///< the plant's H theta_dot + G [N m]
  Vec2 J_dot_w;             ///< the plant's Jdot theta_dot of (7) [m/s^2]
  Vec2 lambda;              ///< the front foot's ground force, the multiplier of (12) [N]
  Vec5 theta_ddot;          ///< (9) [rad/s^2]
  Vec3 p_ddot;              ///< (13) [m/s^2, rad/s^2]
};

/// dx/dt of ClosedLoop::rhs on a hold interval (LoopWorkspace::hold set: the actuators'
/// output drives the plant, (integral of e)' = 0), in one pass.  Immutable after construction
/// (thread safe); allocates nothing.  Where the fast path does not apply -- a state the
/// algebraic inverse kinematics rejects (out of reach, a straight knee), a non-finite state,
/// a non-positive pivot or a non-finite acceleration -- rhs evaluates the reference
/// ClosedLoop::rhs, which returns its value or throws its own SimulationFailure: every
/// failure keeps the reference's status and message.
class FusedHoldPlant {
public:
  /// Built once per sample from the reference loop (which must outlive it); the joint
  /// friction is the loop's implementation's (none without one).
  explicit FusedHoldPlant(const ClosedLoop& reference);

  /// dx/dt for the driver; ws.hold must be set (the actuators' output of the interval).
  void rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const;

  /// The fast path alone: false (dxdt unspecified) where the reference must decide.
  bool fused_rhs(const State& x, State& dxdt, double t, const ActuatorSegment& hold) const;

  /// fused_rhs with everything it computes on the way: false (pt unspecified) where the
  /// reference must decide; else dx/dt is (p_dot, pt.p_ddot, 0), fused_rhs's bit for bit.
  bool fused_point(const State& x, double t, const ActuatorSegment& hold, HoldPoint& pt) const;

  const ClosedLoop& reference() const { return reference_; }

private:
  const ClosedLoop& reference_;
  fused::ModelSide plant_;
  double L_; ///< step length of the plant [m]
  /// The loop's implementation when its joint friction is on, else nullptr.
  const ImplementationConfig* friction_;
};

} // namespace bipedmc
