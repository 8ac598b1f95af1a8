// Sliding mode controller of the paper, (14)-(18), acting on the reduced DSP dynamics (13).
#pragma once

#include "control/controller_config.hpp"
#include "control/torque_distribution.hpp"
#include "model/biped_model.hpp"
#include "model/constrained_dynamics.hpp"
#include "reference/dsp_reference.hpp"

namespace bipedmc {

/// Measurements available to the controller (assumption 2 of the paper).
struct ControllerInput {
  Vec5 theta;     ///< measured absolute angles [rad]
  Vec5 theta_dot; ///< [rad/s]
  Vec3 p;         ///< measured hip position and trunk angle [m, m, rad]
  Vec3 p_dot;     ///< [m/s, m/s, rad/s]
  Vec3 e_int;     ///< integral of e over [0, t] (a controller state) [m s, m s, rad s]
  ReferencePoint ref;
};

/// Everything the control law computes; T is applied to the plant.
struct ControllerOutput {
  Vec5 T;     ///< generalized torques (17)/(18) [N m]
  Vec5 T_eq;  ///< equivalent control T_hat of (16) [N m]
  Vec3 e;     ///< p - p_d
  Vec3 e_dot; ///< p_dot - p_dot_d
  Vec3 s;     ///< sliding variable (14)
  Vec3 u;     ///< PD reference acceleration (15)
  Vec3 k;     ///< switching term, sw(alpha s) (|C_hat| eta + sigma) [m/s^2, rad/s^2]
  Vec3 C_eta; ///< |C_hat| eta, the s-space image of the torque-space bound [m/s^2, rad/s^2]
  /// Null-space part of T: T - (T_eq - C_hat^- k), zero for the paper's pseudo-inverse;
  /// C_hat T_null = 0, so it leaves the estimated model's motion unchanged [N m].
  Vec5 T_null;
};

/// Per-thread scratch space of the controller (the estimated model's reduced dynamics).
struct ControllerWorkspace {
  ReducedDynamics model_hat;
};

/// The control law with the estimated model phi_hat.  Immutable after construction and
/// safe to share between threads; all scratch lives in ControllerWorkspace.
class SlidingModeController {
public:
  SlidingModeController(const BipedModel& estimate, const ControllerConfig& config);
  void compute(const ControllerInput& in, ControllerWorkspace& ws, ControllerOutput& out) const;
  const ControllerConfig& config() const { return config_; }
  const BipedModel& estimate() const { return estimate_; }

private:
  BipedModel estimate_;
  ControllerConfig config_;
};

/// C^- v = C^T (C C^T)^-1 v, the right pseudo-inverse used in (16)-(18).
Vec5 pseudo_inverse_apply(const Mat35& C, const Vec3& v);

} // namespace bipedmc
