// The closed loop's right-hand side fused into one pass (issue #13, item 2; the maths in
// src/sim/fused_closed_loop.md): the plant (13) and the controller's model (14)-(18) at the
// same angles share every sine and cosine, the inverse kinematics is algebraic (one sincos,
// four square roots), the plant's acceleration comes from the Schur complement of the
// constraint (12) without forming B and C, and the controller forms only C_hat and
// B_hat p_dot.  ClosedLoop (sim/closed_loop.hpp) stays the reference implementation:
// tests/test_fused_closed_loop.cpp checks this path against its rhs(), and the output rows
// of the fused path (sim/fused_recorder.hpp) against its evaluate().
#pragma once

#include "control/controller_config.hpp"
#include "model/biped_model.hpp"
#include "sim/actuator.hpp"
#include "sim/closed_loop.hpp"
#include "sim/fused_model.hpp"

namespace bipedmc {

/// What the fused evaluation at one state computes on its way to dx/dt, kept for the output
/// rows (sim/fused_recorder.hpp): the shared trigonometry, the control law (14)-(18) and the
/// plant's constrained acceleration (12)-(13).
struct FusedPoint {
  fused::Trig tr;              ///< sines and cosines of the link angles and their differences
  Vec5 w, w2;                  ///< theta_dot of (8) [rad/s] and its squares
  ReferencePoint ref;          ///< the reference at t
  Vec3 e, s, u, k, C_eta;      ///< ControllerOutput's e, s, u, k and C_eta of (14)-(18)
  fused::InputMatrix hat;      ///< the estimate's C_hat of (13) with its factors
  fused::Cholesky<3> G_hat;    ///< C_hat C_hat^T = L L^T of (16), if G_hat_factored
  bool G_hat_factored = false; ///< the pseudo-inverse distribution factors it for T
  Vec5 h_hat;                  ///< the estimate's H theta_dot + G [N m]
  Vec3 B_p_dot_hat;            ///< B_hat p_dot [m/s^2, rad/s^2]
  Vec5 T;                      ///< the controller's torque (17)/(18) [N m]
  /// The generalized torque on the plant [N m]: T in the ideal loop; under sampled-data
  /// control (fused_point_held) the actuators' output T_act plus the joint friction.
  Vec5 T_plant;
  Vec6 tau_act;             ///< fused_point_held: the actuators' output at t [N m]
  Vec5 T_act;               ///< fused_point_held: its generalized torque [N m]
  fused::InputMatrix plant; ///< the plant's D = L L^T, Ybar, S_c2 (factor only; finish for C)
  Vec5 h;                   ///< the plant's H theta_dot + G [N m]
  Vec2 J_dot_w;             ///< the plant's Jdot theta_dot of (7) [m/s^2]
  Vec2 lambda;              ///< the front foot's ground force, the multiplier of (12) [N]
  Vec5 theta_ddot;          ///< (9) [rad/s^2]
  Vec3 p_ddot;              ///< (13) [m/s^2, rad/s^2]
};

/// dx/dt of ClosedLoop::rhs for the ideal continuous-time loop (every [implementation]
/// effect that acts on the right-hand side off), computed in one pass.  Immutable after
/// construction (thread safe); it allocates nothing and needs no workspace of its own.
/// Wherever the fast path does not apply -- a loop with torque limits, joint friction or
/// sampled-data control, a state the inverse kinematics rejects (unreachable, straight
/// knee), a non-finite state, torque or acceleration -- it evaluates the reference
/// ClosedLoop::rhs instead, which returns its value or throws its own SimulationFailure:
/// every failure keeps the reference's status and message.
class FusedClosedLoop {
public:
  /// Built once per sample from the reference loop (which must outlive it).
  explicit FusedClosedLoop(const ClosedLoop& reference);

  /// True when the fused path covers `loop`: no implementation effect on the right-hand side
  /// (torque limits, joint friction, sampled-data control); ground_mu acts on the output only.
  static bool covers(const ClosedLoop& loop);

  /// dx/dt for Odeint.  `ws` is used only by the reference path (fallback).
  void rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const;

  /// The fast path alone: false (dxdt unspecified) where the reference must decide.
  bool fused_rhs(const State& x, State& dxdt, double t) const;

  /// fused_rhs with everything it computes on the way: false (pt unspecified) where the
  /// reference must decide; else dx/dt is (p_dot, pt.p_ddot, pt.e), fused_rhs's bit for bit.
  bool fused_point(const State& x, double t, FusedPoint& pt) const;

  /// fused_point of a loop under sampled-data control at a state between two control
  /// instants (src/sim/fused_closed_loop.md, section 8): the control law (14)-(18) at the true
  /// state with the held integral of e (what the output rows record), and the plant driven by
  /// the actuators' output hold.output(t) plus the plant-only joint friction of the loop's
  /// implementation, as ClosedLoop::evaluate with LoopWorkspace::hold set.  Every
  /// [implementation] effect is covered (the torque limit and the sensing act on the commands
  /// at the instants only).  False (pt unspecified) where the reference must decide.
  bool fused_point_held(const State& x, double t, const ActuatorSegment& hold, FusedPoint& pt) const;

  /// States fused_rhs_batch evaluates in one call (two pairs of lanes of sim/lanes.hpp; four
  /// lanes of one AVX register in the x86-64-v3 build).
  static constexpr int kBatchLanes = 4;

  /// fused_rhs on the n <= kBatchLanes states x[i] at the times t[i] at once, one state per
  /// lane (fused_closed_loop_batch.cpp; fused_closed_loop.md, "6. Several states at once").  Bit
  /// i of the result is set where fused_rhs(x[i], dxdt[i], t[i]) returns true, and then
  /// dxdt[i] is its value bit for bit (in the x86-64-v3 build, to rounding: there the scalar
  /// code is contracted into fused multiply-adds and the lanes are not; a lane is then bit for
  /// bit the same state evaluated alone); elsewhere dxdt[i] is left as it was.
  unsigned fused_rhs_batch(const State* x, State* dxdt, const double* t, int n) const;

  /// rhs(x[i], dxdt[i], t[i], ws) for i = 0 .. n-1 (any n): the accepted lanes of
  /// fused_rhs_batch, the others by the reference in increasing i, so that the first lane
  /// the reference fails throws its SimulationFailure, as the loop of n calls of rhs would.
  /// `attempted` (optional) receives the number of calls that loop would have made: n, or
  /// i + 1 when lane i throws.
  void rhs_batch(const State* x, State* dxdt, const double* t, int n, LoopWorkspace& ws,
                 int* attempted = nullptr) const;

  const ClosedLoop& reference() const { return reference_; }
  /// The plant's constants (the output rows need its C, sim/fused_recorder.hpp).
  const fused::ModelSide& plant_side() const { return plant_; }

  /// The configuration alone (section 2): pt's tr, w and w2 at the state x (the algebraic
  /// inverse kinematics and theta_dot of (8)), without the law or the plant; false (pt
  /// unspecified) where the reference must decide.  What the sensors read (sensing).
  bool fused_configuration(const State& x, FusedPoint& pt) const;

  /// The law (14)-(18) alone (pt's tr, w, w2, ref, e, s, u, k, C_eta, hat, G_hat, h_hat,
  /// B_p_dot_hat, T) at a measured state: the angles theta and rates theta_dot as the sensors
  /// give them, p and p_dot the task coordinates the controller computes from them, and the
  /// discrete integral of e (src/sim/implementation.md, "Sensing"): the controller's model at
  /// sin/cos of the measured angles (five sincos, section 1), B_hat p_dot with W_hat^-1 [p_dot; 0]
  /// at them (section 4).  As SlidingModeController::compute of that ControllerInput to rounding.
  /// False (pt unspecified) where the reference must decide (a non-finite input or torque, a
  /// non-positive pivot).
  bool fused_law_at(const Vec5& theta, const Vec5& theta_dot, const Vec3& p, const Vec3& p_dot,
                    const Vec3& e_int, double t, FusedPoint& pt) const;

private:
  /// The law of sections 1 and 4 at the shared trigonometry tr and the rates w (w2 = w^2):
  /// fills pt's controller members; false where a pivot or the torque fails.
  bool law(const fused::Trig& tr, const Vec5& w, const Vec5& w2, const Vec3& p, const Vec3& p_dot,
           const Vec3& e_int, double t, FusedPoint& pt) const;

  /// fused_point and fused_point_held: hold == nullptr, the plant under the control law's T.
  bool point(const State& x, double t, const ActuatorSegment* hold, FusedPoint& pt) const;

  /// fused_rhs_batch on n <= lanes of the vector type V (sim/lanes.hpp) at once.
  template <class V> unsigned fused_lanes(const State* x, State* dxdt, const double* t, int n) const;

  /// One side of the loop: the plant (true parameters) or the controller's estimate.
  using Side = fused::ModelSide;

  const ClosedLoop& reference_;
  bool covered_;
  Side plant_, hat_;
  double L_;              ///< step length of the plant [m]
  Vec3 Lambda_, Lambda2_; ///< Lambda and Lambda^2 of (14)-(15)
  Vec3 alpha_, sigma_;    ///< (17)/(18)
  Vec5 eta_;              ///< torque-space bound [N m]
  Switching switching_;
  TorqueDistribution distribution_;
  double min_load_share_;
  /// The loop's implementation when its joint friction is on (fused_point_held), else nullptr.
  const ImplementationConfig* friction_;
};

} // namespace bipedmc
