// Observer of the integration driver (sim/integrate_on_grid.hpp) for the biped's closed loop:
// evaluates the loop at every output time and stores what a SimulationResult reports,
// including the Lyapunov diagnostics of (19)-(21).
#pragma once

#include "sim/closed_loop.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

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
