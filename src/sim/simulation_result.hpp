// Time series and outcome of one closed-loop DSP simulation.
#pragma once

#include <limits>
#include <string>

#include <Eigen/Core>

#include "control/controller_config.hpp"
#include "model/biped_params.hpp"

namespace bipedmc {

/// Outcome of a simulation.  A failing run is reported with its reason, never as NaN.  The
/// statuses fall into two classes (src/campaign/README.md, "Failures"): design failures, where the
/// offline design of (20)-(21) has no answer for the sample's estimated model and there is no
/// controller to run (design_infeasible, design_unreachable), and closed-loop failures, where the
/// controller ran and the robot or its simulation failed (the others but ok).
enum class SimStatus : int {
  kOk = 0,
  kUnreachable = 1,       ///< inverse kinematics failed: a leg cannot span its distance
  kSingular = 2,          ///< straight knee: [R; J] lost rank
  kIntegrationFailed = 3, ///< step budget exhausted, step size underflow or non-finite state
  kContactLost = 4,       ///< a normal force <= 0 at an output time (the run is still complete)
  kDesignInfeasible = 5,  ///< alpha from (21) impossible (nu_i >= 1) for this sample's estimate
  kNumerical = 6, ///< a non-finite value (overflow, 0/0) in the right-hand side or a recorded quantity
  kSlip = 7,      ///< |F_x| > mu F_y at a foot, mu = implementation.ground_mu (the series end at that row)
  /// The estimated model cannot reach the reference (inverse kinematics) where alpha is designed
  /// from it by (21): a design failure (a plant that cannot reach it is kUnreachable).
  kDesignUnreachable = 8,
};
inline constexpr int kNumSimStatus = 9;
const char* to_string(SimStatus status);

/// The offline design of (20)-(21) gave no controller for the sample (nothing was simulated).
constexpr bool is_design_failure(SimStatus s) {
  return s == SimStatus::kDesignInfeasible || s == SimStatus::kDesignUnreachable;
}
/// The controller ran and the closed loop failed: slip, contact lost, or a failure of the
/// kinematics or the integration.
constexpr bool is_closed_loop_failure(SimStatus s) {
  return s != SimStatus::kOk && !is_design_failure(s);
}
/// A contact failure: the motion reached the first output row where the contact fails (a slip or
/// a normal force <= 0), and the series end at that row.  Its metrics are those of the rows up to
/// it; with AfterFailure::kHoldContact the same run goes on as if the contact held.
constexpr bool is_contact_failure(SimStatus s) {
  return s == SimStatus::kSlip || s == SimStatus::kContactLost;
}
/// The class of a status: "ok", "design" (is_design_failure) or "closed_loop" (is_closed_loop_failure).
constexpr const char* failure_class(SimStatus s) {
  return s == SimStatus::kOk ? "ok" : is_design_failure(s) ? "design" : "closed_loop";
}

/// Row-major N x k series, one row per output time; contiguous for HDF5.
using Series = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct SimulationResult {
  SimStatus status = SimStatus::kOk;
  std::string message; ///< reason when status != kOk

  BipedParams true_params;     ///< plant
  BipedParams estimate_params; ///< controller's model
  ControllerConfig controller; ///< gains actually used (alpha resolved through (21) if asked)
  Vec3 nu = Vec3::Zero();      ///< nu_i of (20) used for alpha (max over the reference), see docs
  /// Torque limit of each actuator in force (implementation.torque_limit; 0 = unlimited) [N m].
  Vec6 torque_limit = Vec6::Zero();

  // Uniform output grid, N rows (N = number of output times actually reached).
  Eigen::VectorXd t;            ///< [s]
  Series theta;                 ///< N x 5 [rad]
  Series theta_dot;             ///< N x 5 [rad/s]
  Series theta_ddot;            ///< N x 5 [rad/s^2]
  Series T;                     ///< N x 5 generalized torques conjugate to theta [N m]
  Series tau;                   ///< N x 6 actuator torques (rear ankle ... front ankle) [N m]
  Series p;                     ///< N x 3 (x_h [m], y_h [m], theta_3 [rad])
  Series p_dot;                 ///< N x 3
  Series p_ref;                 ///< N x 3
  Series p_dot_ref;             ///< N x 3
  Series e;                     ///< N x 3, e = p - p_d
  Series s;                     ///< N x 3, sliding variable (14)
  Series lambda;                ///< N x 2, ground force on the front foot tip (== grf_front) [N]
  Series grf_rear;              ///< N x 2, ground force on the rear foot (x forward, y up) [N]
  Series grf_front;             ///< N x 2, ground force on the front foot [N]
  Eigen::VectorXd mu_required;  ///< N, max over both feet of |F_x| / F_y (inf when F_y <= 0)
  Eigen::VectorXd mu_com_bound; ///< N, |F_x| / F_y of the total ground force: the CoM lower bound of mu

  // Lyapunov diagnostics of (19)-(21) along the motion, with the true and the estimated
  // model both known (src/control/README.md).
  Series delta_D;        ///< N x 5, torque-space uncertainty Delta_D = T_hat + T_null - T* [N m]
  Series C_delta_D;      ///< N x 3, C Delta_D, what the switching term must cancel [m/s^2, rad/s^2]
  Series switching_gain; ///< N x 3, (|C_hat| eta)_i + sigma_i [m/s^2, rad/s^2]
  Series K_diag;         ///< N x 3, diagonal K_ii of K = C C_hat^- (the paper's K_min bounds it) [-]
  Series K_coupling;     ///< N x 3, sum_{j != i} |K_ij| ((|C_hat| eta)_j + sigma_j): the other rows'
                         ///< switching terms leaking into row i [m/s^2, rad/s^2]

  /// Row of the first output time where the contact fails (status slip or contact_lost; -1
  /// otherwise): the series end there, and with AfterFailure::kHoldContact they go on past it.
  long failure_row = -1;

  // Status slip: where it began (NaN / -1 otherwise).
  double slip_time = std::numeric_limits<double>::quiet_NaN();  ///< first output time with slip [s]
  int slip_foot = -1;                                           ///< 0 rear, 1 front
  double slip_ratio = std::numeric_limits<double>::quiet_NaN(); ///< |F_x| / F_y there [-]

  long steps = 0;           ///< accepted integrator steps
  long rhs_evaluations = 0; ///< right-hand-side evaluations
  double wall_time = 0.0;   ///< [s]
};

} // namespace bipedmc
