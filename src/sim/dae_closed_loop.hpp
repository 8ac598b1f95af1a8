// The same closed loop integrated in the full coordinates theta: the DAE (2) solved as a
// KKT system at every evaluation.  This is the verification formulation: the production
// plant (closed_loop.hpp) integrates the reduced coordinates p, and
// tests/test_closed_loop.cpp shows that both give the same motion.
#pragma once

#include <array>

#include "control/sliding_mode_controller.hpp"
#include "reference/dsp_reference.hpp"

namespace bipedmc {

/// State: theta (5), theta_dot (5), integral of e (3).
inline constexpr int kDaeStateSize = 13;
using DaeState = std::array<double, kDaeStateSize>;
enum DaeStateBlock : int { kDaeTheta = 0, kDaeThetaDot = 5, kDaeEint = 10 };

class DaeClosedLoop {
public:
  DaeClosedLoop(const BipedModel& plant, const SlidingModeController& controller,
                const DspReference& reference)
      : plant_(plant), controller_(controller), reference_(reference) {}

  /// theta_ddot from the KKT solution of (2) with T from the controller, which measures
  /// p = p(theta) of (3) and p_dot = R theta_dot.
  void rhs(const DaeState& x, DaeState& dxdt, double t, ControllerWorkspace& ws) const;

  /// State consistent with the constraints for a given p, p_dot (inverse kinematics and (8)).
  static DaeState consistent_state(const BipedModel& plant, const Vec3& p, const Vec3& p_dot);

private:
  const BipedModel& plant_;
  const SlidingModeController& controller_;
  const DspReference& reference_;
};

} // namespace bipedmc
