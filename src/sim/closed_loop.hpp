// Right-hand side of the closed loop: true-parameter DSP plant (13) + sliding mode controller.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "control/sliding_mode_controller.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"
#include "reference/dsp_reference.hpp"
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
};

/// Per-thread scratch space of the closed loop.
struct LoopWorkspace {
  ReducedDynamics plant;
  ControllerWorkspace controller;
  LoopSnapshot snap;
};

/// The closed loop as an ODE x_dot = f(x, t).  Holds references to immutable data only.
class ClosedLoop {
public:
  ClosedLoop(const BipedModel& plant, const SlidingModeController& controller, const DspReference& reference)
      : plant_(plant), controller_(controller), reference_(reference) {}

  /// Full evaluation at (x, t): configuration by inverse kinematics (closed form, so the
  /// constraint (1) holds to rounding), theta_dot from (8), control, p_ddot from (13).
  /// Throws SimulationFailure when the configuration is unreachable or singular, and
  /// (status numerical) when the state, the torque or the acceleration is not finite.
  void evaluate(const State& x, double t, LoopWorkspace& ws) const;

  /// dx/dt for Odeint.
  void rhs(const State& x, State& dxdt, double t, LoopWorkspace& ws) const;

  const BipedModel& plant() const { return plant_; }
  const SlidingModeController& controller() const { return controller_; }
  const DspReference& reference() const { return reference_; }

private:
  const BipedModel& plant_;
  const SlidingModeController& controller_;
  const DspReference& reference_;
};

} // namespace bipedmc
