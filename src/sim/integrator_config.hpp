// Settings of the integration: stepper, tolerances, output grid.  Units are SI.
#pragma once

#include <cmath>
#include <string>

#include "base/describe.hpp"

namespace bipedmc {

/// Values of integrator.stepper.
inline constexpr Names<6> kStepperNames = {"dopri5",      "cash_karp", "fehlberg78",
                                           "rosenbrock4", "rk4",       "radau5"};

/// Values of integrator.rhs.
inline constexpr Names<2> kRhsNames = {"reference", "fused"};

/// Odeint stepper and tolerances.
struct IntegratorConfig {
  /// "dopri5" (Dormand-Prince 5(4), dense output), "cash_karp" (5(4)), "fehlberg78" (7(8)),
  /// "rosenbrock4" (stiff, dense output, finite-difference Jacobian), "rk4" (fixed step dt_fixed),
  /// "radau5" (Radau IIA order 5, stiffly accurate, dense output; src/sim/radau5.md)
  /// Default radau5 with the fused right-hand side at 1e-10, Jacobian rate 0.03 and Newton
  /// tolerance 0.03: the fast path of issue #13, every metric within 1e-4 of dopri5 at 1e-12
  /// on 200 campaign samples of paper.toml and paper_symmetric.toml (results/work_precision.md).  Every
  /// committed study uses it (their results were regenerated with it: results/fast_path/README.md).
  std::string stepper = "radau5";
  /// Right-hand side of the continuous-time loop: "fused" (FusedClosedLoop, one pass sharing
  /// the trigonometry, the same derivative to rounding, and the design's nu of (20) from the
  /// same model; src/sim/fused_closed_loop.md) or "reference" (ClosedLoop, the readable model
  /// code).  "fused" also records the output rows from the same quantities (FusedRecorder,
  /// fused_closed_loop.md section 7); torque limits and joint friction of the continuous-time
  /// loop use the reference right-hand side and rows.  Under sampled-data control "fused" runs
  /// the fused hold intervals, law and rows (fused_closed_loop.md section 8) and "reference" the
  /// path before issue #33 (src/sim/implementation.md, "Right-hand side and stepper").
  std::string rhs = "fused";
  /// (dopri5 needs 1e-7, the cheapest choice of the first work-precision study.)
  double abs_tol = 1e-10;   ///< absolute tolerance of the error-controlled stepper
  double rel_tol = 1e-10;   ///< relative tolerance
  double dt_output = 1e-3;  ///< uniform output grid [s]
  double dt_fixed = 1e-5;   ///< step of the fixed-step stepper [s]
  long max_steps = 2000000; ///< steps before the integration counts as failed
  /// radau5 only: the Newton contraction rate above which the Jacobian is recomputed (RADAU5's
  /// WORK(3), whose own default is 0.001); 0.03 keeps one Jacobian (9 right-hand sides) over
  /// more steps: 25-35 % fewer evaluations at the same accuracy (results/work_precision.md).
  double jacobian_rate = 0.03;
  /// radau5 only: the Newton iteration's stopping tolerance κ, relative to the step's error
  /// tolerance (RADAU5's WORK(4), whose own default is min(0.03, rtol'^½) with rtol' = 0.1
  /// rel_tol^(2/3): 1.5e-4 at 1e-10); 0.03 needs 38 % fewer Newton iterations on the paper
  /// sample at the same accuracy (results/work_precision.md, "The Newton tolerance").
  double newton_tolerance = 0.03;
  /// Largest number of output rows; a row of a simulation holds 69 doubles (552 bytes), so the
  /// default bounds one trajectory to about 0.55 GB.
  long max_output_rows = 1000000;
};

/// Rows of the uniform output grid over [0, duration], both ends included: floor(duration /
/// dt_output) + 1 (the 1e-9 absorbs the rounding of a duration that is a multiple of dt_output).
/// A double, so that a tiny dt_output cannot overflow before it is compared with a bound.
inline double output_row_count(double duration, const IntegratorConfig& c) {
  return std::floor(duration / c.dt_output + 1e-9) + 1.0;
}

/// [integrator] of a study file.
template <class Archive> void describe(Archive& a, IntegratorConfig& c) {
  a.choice("stepper", c.stepper, kStepperNames,
           {"", "stepper: dopri5, cash_karp (5(4)), fehlberg78 (7(8)), rosenbrock4 (stiff), rk4 (fixed step) "
                "of odeint; "
                "radau5 (Radau IIA-5, stiffly accurate)"});
  a.choice("rhs", c.rhs, kRhsNames,
           {"",
            "right-hand side: fused (one pass, same derivative to rounding; also the design's nu of (20); "
            "output rows from the same pass; src/sim/fused_closed_loop.md) or reference (the model code)"});
  a.field("abs_tol", c.abs_tol,
          {"1", "absolute tolerance of the error-controlled stepper", range::closed(1e-15, 1.0)});
  a.field("rel_tol", c.rel_tol, {"1", "relative tolerance", range::closed(1e-15, 1.0)});
  a.field("dt_output", c.dt_output, {"s", "uniform output grid, <= reference.duration", range::kPositive});
  a.field("dt_fixed", c.dt_fixed, {"s", "step of the fixed-step stepper (rk4)", range::closed(1e-9, 1.0)});
  a.field("max_steps", c.max_steps,
          {"", "steps before the integration counts as failed", range::closed(1.0, 1e12)});
  a.field("jacobian_rate", c.jacobian_rate,
          {"1", "radau5: Newton rate above which the Jacobian is recomputed (RADAU5's WORK(3))",
           range::left_open(0.0, 0.5)});
  a.field("newton_tolerance", c.newton_tolerance,
          {"1", "radau5: Newton stopping tolerance relative to the error tolerance (RADAU5's WORK(4))",
           range::left_open(0.0, 0.5)});
  a.field("max_output_rows", c.max_output_rows,
          {"", "largest number of output rows, reference.duration / dt_output + 1", range::closed(1.0, 1e7)});
}

} // namespace bipedmc
