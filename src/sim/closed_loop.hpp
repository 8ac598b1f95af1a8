// Right-hand side of the closed loop: true-parameter DSP plant (13) + sliding mode controller.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "control/sliding_mode_controller.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"
#include "reference/dsp_reference.hpp"
#include "sim/actuator.hpp"
#include "sim/implementation_config.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// Reduced-coordinate state: p (3), p_dot (3), integral of e (3).
inline constexpr int kStateSize = 9;
using State = std::array<double, kStateSize>;
enum StateBlock : int { kStateP = 0, kStatePdot = 3, kStateEint = 6 };

/// A failure detected while evaluating the closed loop (never a NaN).
class SimulationFailure : public std::runtime_error {
public:
  SimulationFailure(SimStatus status, const std::string& what) : std::runtime_error(what), status_(status) {}
  SimStatus status() const { return status_; }

private:
  SimStatus status_;
};

/// Throws SimulationFailure(kNumerical, "non-finite QUANTITY at t = T s").
[[noreturn]] void throw_non_finite(const char* quantity, double t);

/// Everything the loop computes at one instant; filled by ClosedLoop::evaluate.
struct LoopSnapshot {
  Vec5 theta, theta_dot;
  Vec3 p, p_dot, p_ddot;
  ReferencePoint ref;
  ControllerOutput control;
  /// Generalized torque of the actuators [N m]: control.T in the ideal loop; the saturated
  /// torque, or under sampled-data control the held (lagged) actuator output.
  Vec5 T_act;
  Vec6 tau_act;             ///< the actuators' torques behind T_act, when has_tau_act [N m]
  bool has_tau_act = false; ///< false: tau is actuator_from_generalized(T_act)
  /// Generalized torque acting on the plant: T_act plus the plant-only joint friction [N m].
  Vec5 T_plant;
};

/// Per-thread scratch space of the closed loop.
struct LoopWorkspace {
  ReducedDynamics plant;
  ControllerWorkspace controller;
  LoopSnapshot snap;
  /// Under sampled-data control, the actuators' output between two command changes
  /// (sim/actuator.hpp); nullptr: the controller's torque acts at once (continuous time).
  const ActuatorSegment* hold = nullptr;
};

/// The closed loop as an ODE x_dot = f(x, t).  Holds references to immutable data only.
class ClosedLoop {
public:
  /// `implementation` (sim/implementation_config.hpp), when given, adds the torque limits and
  /// the plant-only joint friction; nullptr (or every effect off) is the ideal loop.
  ClosedLoop(const BipedModel& plant, const SlidingModeController& controller, const DspReference& reference,
             const ImplementationConfig* implementation = nullptr)
      : plant_(plant), controller_(controller), reference_(reference), implementation_(implementation) {}

  /// Full evaluation at (x, t): configuration by inverse kinematics (closed form, so the
  /// constraint (1) holds to rounding), theta_dot from (8), control, p_ddot from (13).
  /// Throws SimulationFailure when the configuration is unreachable or singular, and
  /// (status numerical) when the state, the torque or the acceleration is not finite.
  /// With ws.hold set the plant is driven by the held actuator output; the control law is
  /// then evaluated only when `with_controller` (for the recorded e, s and diagnostics).
  void evaluate(const State& x, double t, LoopWorkspace& ws, bool with_controller = true) const;

  /// The control law alone at (x, t) (a control instant of the sampled-data loop): fills
  /// ws.snap's configuration, reference and control; no plant dynamics.
  void control(const State& x, double t, LoopWorkspace& ws) const;

  /// dx/dt for Odeint.
  void rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const;

  const BipedModel& plant() const { return plant_; }
  const SlidingModeController& controller() const { return controller_; }
  const DspReference& reference() const { return reference_; }
  const ImplementationConfig* implementation() const { return implementation_; }

private:
  void configuration(const State& x, double t, LoopWorkspace& ws) const;

  const BipedModel& plant_;
  const SlidingModeController& controller_;
  const DspReference& reference_;
  const ImplementationConfig* implementation_;
};

/// Generalized torque of the plant-only joint friction at theta_dot (src/sim/implementation.md):
/// per joint tau_f = -b q_dot - F_c tanh(q_dot / w), q_dot = A theta_dot, T_f = A^T tau_f.
Vec5 joint_friction_torque(const ImplementationConfig& c, const Vec5& theta_dot);

} // namespace bipedmc
