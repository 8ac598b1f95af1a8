// Observer of the integration driver (sim/integrate_on_grid.hpp) for the biped's closed loop:
// evaluates the loop at every output time and stores what a SimulationResult reports,
// including the Lyapunov diagnostics of (19)-(21).
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// The values of one output row before they are stored: what the reference evaluation
/// (BipedRecorder) and the fused one (FusedRecorder, sim/fused_recorder.hpp) compute.
struct RowValues {
  Vec5 theta, theta_dot, theta_ddot; ///< [rad, rad/s, rad/s^2]
  Vec5 T;                            ///< the actuators' generalized torque [N m]
  Vec6 tau;                          ///< the actuators' torques behind T [N m]
  Vec3 p, p_dot, p_ref, p_dot_ref;   ///< task coordinates and the reference
  Vec3 e, s;                         ///< tracking error and sliding variable (14)
  Vec2 lambda;                       ///< the front foot's ground force (12b) [N]
  Vec2 rear;                         ///< the rear foot's, by the momentum balance [N]
  Vec5 delta_D;                      ///< Delta_D = T_eq + T_null - T* (src/control/README.md) [N m]
  Vec3 C_delta_D;                    ///< C Delta_D [m/s^2, rad/s^2]
  Vec3 switching_gain;               ///< (|C_hat| eta)_i + sigma_i [m/s^2, rad/s^2]
  Mat3 K;                            ///< K = C C_hat^- of (20)
};

/// observer(x, t, row) for ode::integrate_on_grid: fills row `row` of the result's series.
/// Holds references to the loop, its workspace and the result; the workspace is the one the
/// right-hand side uses (every evaluation overwrites it).
class BipedRecorder {
public:
  /// Sizes every series of `r` to `n` rows.
  BipedRecorder(const ClosedLoop& loop, LoopWorkspace& ws, SimulationResult& r, int n);

  /// Evaluates the loop at (x, t) and stores row `row`.  Throws SimulationFailure when the
  /// configuration is unreachable or singular, or (status numerical) when a stored value is
  /// not finite; the row then does not count, so no series ever holds a NaN.
  void operator()(const State& x, double t, int row);

  /// Stores `v` as row `row` at time t (what operator() does after its evaluation).  Throws
  /// SimulationFailure (status numerical) when a stored value is not finite; the row then
  /// does not count.
  void store(const RowValues& v, double t, int row);

  /// Rows stored so far (the rows before the first failure).
  int rows() const { return rows_; }

  /// Cuts every series of the result to rows().
  void truncate() const;

private:
  void check_row_finite(int row, double t) const;

  const ClosedLoop& loop_;
  LoopWorkspace& ws_;
  SimulationResult& r_;
  int rows_ = 0;
};

/// Cuts every series of `r` to its first n rows.
void truncate_rows(SimulationResult& r, int n);

} // namespace bipedmc
