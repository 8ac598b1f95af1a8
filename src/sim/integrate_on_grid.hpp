// Generic integration driver: x' = f(x, t) from t = 0 on a uniform output grid, with one of
// five Boost.Odeint steppers or the project's Radau IIA-5 (sim/radau5.hpp).  Knows nothing of the biped: the
// closed loop is one system, its recording one observer (src/sim/biped_recorder.hpp).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include <boost/numeric/odeint.hpp>

#include "sim/radau5.hpp"

namespace bipedmc::ode {

/// The steppers the driver runs.
enum class Stepper {
  kDopri5,      ///< Dormand-Prince 5(4), error-controlled, dense output
  kCashKarp,    ///< Cash-Karp 5(4), error-controlled, steps shortened to land on the grid
  kFehlberg78,  ///< Fehlberg 7(8), error-controlled, steps shortened to land on the grid
  kRosenbrock4, ///< Rosenbrock 4 (stiff, corrected coefficients), finite-difference Jacobian, dense output
  kRk4,         ///< classical Runge-Kutta 4, fixed step
  kRadau5,      ///< Radau IIA order 5 (stiffly accurate, implicit; sim/radau5.hpp), dense output
};

/// Settings of the stepper and of the step checks.
struct StepperSettings {
  Stepper stepper = Stepper::kDopri5;
  double abs_tol = 1e-7;    ///< absolute tolerance of the error-controlled steppers
  double rel_tol = 1e-7;    ///< relative tolerance
  double dt_fixed = 1e-5;   ///< step of rk4, rounded so that an integer number of steps spans Grid::dt
  long max_steps = 2000000; ///< accepted steps before the integration counts as failed
  /// Stop request polled at every accepted step (a relaxed atomic load): nonzero throws
  /// Cancelled, so that a stop is answered within one step whatever the run's cost.
  const std::atomic<int>* cancel = nullptr;
  double jacobian_rate = radau5::kThet;           ///< radau5: Newton rate above which J is recomputed
  double newton_tolerance = radau5::kRadau5Fnewt; ///< radau5: Newton stopping tolerance (< 0: RADAU5's)
};

/// Uniform output grid t_k = k dt, k = 0 .. n-1.
struct Grid {
  int n = 1;
  double dt = 1e-3;
  double time(int row) const { return row * dt; }
};

/// Work done, updated as the integration goes, so that it is also known after a failure.
struct Stats {
  long steps = 0;           ///< accepted steps
  long rhs_evaluations = 0; ///< right-hand-side evaluations (Rosenbrock: including the Jacobian's)
};

/// A numerical failure of the integration: step budget exhausted, step size underflow or a
/// non-finite state.  The message ends with " at t = <t> s".
class IntegrationFailure : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// The run was asked to stop (StepperSettings::cancel) before it ended: not a result, the
/// caller leaves the item pending and computes it again on resume.
class Cancelled : public std::runtime_error {
public:
  Cancelled() : std::runtime_error("cancelled by a stop request") {}
};

/// Boost 1.74's Rosenbrock 4 coefficients with the sign of d4 corrected: the method's d
/// coefficients (the gamma_i sums multiplying df/dt) are 0.25, -0.1043, 0.1035, -0.0362 in
/// Hairer & Wanner's ROS4 set, but odeint prints +0.0362.  The error only shows for a
/// time-dependent right-hand side -- the biped's closed loop is, through the reference -- where
/// it degrades the method to first order (results/work_precision.md, tests/test_steppers.cpp).
/// The member hides the base's d4.
struct CorrectedRosenbrockCoefficients : boost::numeric::odeint::default_rosenbrock_coefficients<double> {
  const double d4 = -0.3620000000000023e-01;
};

namespace detail {

namespace odeint = boost::numeric::odeint;

[[noreturn]] inline void fail(const std::string& what, double t) {
  std::ostringstream msg;
  msg << what << " at t = " << t << " s";
  throw IntegrationFailure(msg.str());
}

/// The user's system f(x, dxdt, t), counted.  Copies (Odeint takes systems by value) share
/// the counter.
template <class State, class System> struct CountedSystem {
  /// The system's tracking structure, if it declares one (radau5::TrackingBlock).
  static constexpr int kTrackingBlock = radau5::TrackingBlock<System>::value;
  System& f;
  Stats& stats;
  void operator()(const State& x, State& dxdt, double t) const {
    ++stats.rhs_evaluations;
    f(x, dxdt, t);
  }
  /// The system's batched evaluation (radau5::HasBatch), where it has one: counted as the
  /// loop of calls it stands for would be counted.
  template <class S = System>
  auto batch(const State* x, State* dxdt, const double* t, int n, int& attempted) const
      -> decltype(std::declval<S&>().batch(x, dxdt, t, n, attempted)) {
    attempted = 0;
    try {
      f.batch(x, dxdt, t, n, attempted);
    } catch (...) {
      stats.rhs_evaluations += attempted;
      throw;
    }
    stats.rhs_evaluations += attempted;
  }
};

/// What every loop shares: the checks of an accepted step and the observer call at row k
/// (k counts the rows observed so far).
template <class Observer> struct GridLoop {
  const Grid& grid;
  long max_steps;
  const std::atomic<int>* cancel;
  Stats& stats;
  Observer& observer;
  int k = 0;

  template <class State> void accept_step(const State& x, double t, double dt) {
    ++stats.steps;
    if (cancel != nullptr && cancel->load(std::memory_order_relaxed) != 0) throw Cancelled();
    for (double v : x) {
      if (!std::isfinite(v)) fail("non-finite state", t);
    }
    if (stats.steps > max_steps) fail("step budget of " + std::to_string(max_steps) + " steps exhausted", t);
    if (!(dt > 1e-14)) fail("step size underflow (" + std::to_string(dt) + " s)", t);
  }
  template <class State> void observe(const State& x) {
    observer(x, grid.time(k), k);
    ++k;
  }
  bool done() const { return k >= grid.n; }
};

/// Fixed step h = dt / round(dt / dt_fixed) (at least one step per output interval), so the
/// steps land on the grid.
template <class State, class System, class Loop>
void integrate_fixed(System system, State x, double dt_fixed, Loop& in) {
  const long substeps = std::max(1L, std::lround(in.grid.dt / dt_fixed));
  const double h = in.grid.dt / static_cast<double>(substeps);
  odeint::runge_kutta4<State> rk4;
  in.observe(x);
  while (!in.done()) {
    const double t0 = in.grid.time(in.k - 1);
    for (long j = 0; j < substeps; ++j) {
      rk4.do_step(system, x, t0 + j * h, h);
      in.accept_step(x, t0 + (j + 1) * h, h);
    }
    in.observe(x);
  }
}

/// Error-controlled stepper with dense output (Dormand-Prince 5(4), Rosenbrock 4): the
/// output grid is read off the interpolant, the step size is left to the error control.
/// `to_state` / `from_state` convert between the user's state and the stepper's.
template <class State, class Dense, class System, class ToState, class FromState, class Loop>
void integrate_dense(Dense stepper, System system, const State& x0, ToState to_state, FromState from_state,
                     Loop& in) {
  stepper.initialize(from_state(x0), 0.0, std::min(1e-4, in.grid.dt));
  in.observe(x0);
  auto xk = from_state(x0);
  while (!in.done()) {
    const double tk = in.grid.time(in.k);
    while (stepper.current_time() < tk) {
      stepper.do_step(system);
      in.accept_step(to_state(stepper.current_state()), stepper.current_time(), stepper.current_time_step());
    }
    stepper.calc_state(tk, xk);
    in.observe(to_state(xk));
  }
}

// GCC 12 reports -Wmaybe-uninitialized inside Boost.Odeint when a stepper holding
// std::array temporaries is copied into its controlled wrapper (a false positive: the
// temporaries are written before they are read).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

/// Steps an error-controlled stepper from t to `target`, the last step shortened to land on
/// it exactly (t = target on return); dt is the proposed step, carried from call to call.
/// Every accepted step goes through in.accept_step (budget, finite state, cancel).
template <class State, class Controlled, class System, class Loop>
void step_to(Controlled& stepper, System& system, State& x, double& t, double& dt, double target, Loop& in) {
  while (t < target) {
    const bool last = dt >= target - t;
    double h = last ? target - t : dt;
    const double h_tried = h;
    if (stepper.try_step(system, x, t, h) == odeint::success) {
      if (last) t = target; // exactly on the target
      in.accept_step(x, t, h_tried);
      if (!last) dt = h;
    } else {
      dt = h;
      if (!(dt > 1e-14)) fail("step size underflow", t);
    }
  }
}

/// Error-controlled stepper without dense output (Cash-Karp 5(4), Fehlberg 7(8)): the step
/// is shortened to land on every output time.
template <class State, class Controlled, class System, class Loop>
void integrate_controlled(Controlled stepper, System system, State x, Loop& in) {
  double t = 0.0, dt = std::min(1e-4, in.grid.dt);
  in.observe(x);
  while (!in.done()) {
    step_to(stepper, system, x, t, dt, in.grid.time(in.k), in);
    in.observe(x);
  }
}

#pragma GCC diagnostic pop

/// Rosenbrock 4 works on ublas vectors.
using UblasVector = boost::numeric::ublas::vector<double>;
using UblasMatrix = boost::numeric::ublas::matrix<double>;

template <class State> State to_state(const UblasVector& v) {
  State x;
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = v[i];
  return x;
}

template <class State> UblasVector from_state(const State& x) {
  UblasVector v(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    v[i] = x[i];
  return v;
}

} // namespace detail

/// The system f and its Jacobian as Rosenbrock 4 wants them (ublas vectors), the Jacobian
/// J_ij = df_i/dx_j and df/dt from central differences:
///   J e_j = (f(x + h_j e_j, t) - f(x - h_j e_j, t)) / (2 h_j),  h_j = 1e-7 max(1, |x_j|),
///   df/dt = (f(x, t + h_t) - f(x, t - h_t)) / (2 h_t),           h_t = 1e-7,
/// 2 (N + 1) evaluations of f per Jacobian.  `f` is called as f(x, dxdt, t) on State.
template <class State, class System> struct RosenbrockSystem {
  System f;

  void rhs(const detail::UblasVector& v, detail::UblasVector& dxdt, double t) const {
    State d;
    f(detail::to_state<State>(v), d, t);
    dxdt = detail::from_state(d);
  }
  void jacobian(const detail::UblasVector& v, detail::UblasMatrix& J, double t,
                detail::UblasVector& dfdt) const {
    const State x = detail::to_state<State>(v);
    State fp, fm;
    for (std::size_t j = 0; j < x.size(); ++j) {
      State xp = x, xm = x;
      const double h = 1e-7 * std::max(1.0, std::abs(x[j]));
      xp[j] += h;
      xm[j] -= h;
      f(xp, fp, t);
      f(xm, fm, t);
      for (std::size_t i = 0; i < x.size(); ++i)
        J(i, j) = (fp[i] - fm[i]) / (2.0 * h);
    }
    const double ht = 1e-7;
    f(x, fp, t + ht);
    f(x, fm, t - ht);
    for (std::size_t i = 0; i < x.size(); ++i)
      dfdt[i] = (fp[i] - fm[i]) / (2.0 * ht);
  }
  /// The (system, Jacobian) pair Odeint's implicit steppers take.
  auto odeint_pair() const {
    auto rhs_ = [this](const detail::UblasVector& v, detail::UblasVector& dxdt, double t) {
      rhs(v, dxdt, t);
    };
    auto jac_ = [this](const detail::UblasVector& v, detail::UblasMatrix& J, double t,
                       detail::UblasVector& dfdt) { jacobian(v, J, t, dfdt); };
    return std::make_pair(rhs_, jac_);
  }
};

/// Rosenbrock 4 with dense output on x' = f(x, t); `Coefficients` is a parameter only so that
/// tests can show what Boost's own coefficients do.
template <class Coefficients = CorrectedRosenbrockCoefficients, class State, class System, class Observer>
void integrate_rosenbrock4(System&& system, const State& x0, const StepperSettings& settings,
                           const Grid& grid, Observer&& observer, Stats& stats) {
  namespace odeint = boost::numeric::odeint;
  if (grid.n < 1) return;
  using Counted = detail::CountedSystem<State, std::remove_reference_t<System>>;
  const RosenbrockSystem<State, Counted> rosenbrock{Counted{system, stats}};
  detail::GridLoop<std::remove_reference_t<Observer>> in{grid, settings.max_steps, settings.cancel, stats,
                                                         observer};
  detail::integrate_dense(odeint::make_dense_output(settings.abs_tol, settings.rel_tol,
                                                    odeint::rosenbrock4<double, Coefficients>()),
                          rosenbrock.odeint_pair(), x0, detail::to_state<State>, detail::from_state<State>,
                          in);
}

/// Radau IIA-5 (sim/radau5.hpp) on x' = f(x, t); `counters` (optional) receives its Newton
/// and Jacobian counts.
template <class State, class System, class Observer>
void integrate_radau5(System&& system, const State& x0, const StepperSettings& settings, const Grid& grid,
                      Observer&& observer, Stats& stats, Radau5Counters* counters = nullptr) {
  if (grid.n < 1) return;
  detail::CountedSystem<State, std::remove_reference_t<System>> counted{system, stats};
  detail::GridLoop<std::remove_reference_t<Observer>> in{grid, settings.max_steps, settings.cancel, stats,
                                                         observer};
  radau5::integrate<static_cast<int>(std::tuple_size<State>::value)>(
      counted, x0, settings.abs_tol, settings.rel_tol, in,
      [](const std::string& what, double t) { detail::fail(what, t); }, counters, settings.jacobian_rate,
      settings.newton_tolerance);
}

/// Integrates x' = f(x, t) from x0 at t = 0 and calls observer(x, t, row) at every grid time
/// t = row * grid.dt, row = 0 .. grid.n - 1, in order, with t exactly the grid time.
///   * State: a fixed-size container of double (std::array<double, N>).
///   * system(x, dxdt, t): the right-hand side; may throw (the exception passes through).
///   * Each accepted step is checked: finite state, at most settings.max_steps steps, step
///     size > 1e-14 s; a failed check throws IntegrationFailure, and so does a stepper that
///     gives up by itself (Odeint's odeint_error, e.g. Rosenbrock's error control rejecting
///     every step of a NaN right-hand side, whose error norm is never < 1).
///   * settings.cancel, when set, is polled at every accepted step; nonzero throws Cancelled.
///   * stats counts steps and rhs evaluations as it goes (also valid after a throw); the
///     number of observer calls that returned is the number of rows reached.
/// The single dispatch on the stepper choice.
template <class State, class System, class Observer>
void integrate_on_grid(System&& system, const State& x0, const StepperSettings& settings, const Grid& grid,
                       Observer&& observer, Stats& stats) {
  namespace odeint = boost::numeric::odeint;
  if (grid.n < 1) return;
  const detail::CountedSystem<State, std::remove_reference_t<System>> counted{system, stats};
  detail::GridLoop<std::remove_reference_t<Observer>> in{grid, settings.max_steps, settings.cancel, stats,
                                                         observer};
  const double atol = settings.abs_tol, rtol = settings.rel_tol;
  const auto same = [](const State& v) { return v; };
  try {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
    switch (settings.stepper) {
    case Stepper::kRk4: detail::integrate_fixed(counted, x0, settings.dt_fixed, in); return;
    case Stepper::kDopri5:
      detail::integrate_dense(odeint::make_dense_output(atol, rtol, odeint::runge_kutta_dopri5<State>()),
                              counted, x0, same, same, in);
      return;
    case Stepper::kCashKarp:
      detail::integrate_controlled(
          odeint::make_controlled(atol, rtol, odeint::runge_kutta_cash_karp54<State>()), counted, x0, in);
      return;
    case Stepper::kFehlberg78:
      detail::integrate_controlled(
          odeint::make_controlled(atol, rtol, odeint::runge_kutta_fehlberg78<State>()), counted, x0, in);
      return;
    case Stepper::kRosenbrock4: integrate_rosenbrock4(system, x0, settings, grid, observer, stats); return;
    case Stepper::kRadau5: integrate_radau5(system, x0, settings, grid, observer, stats); return;
    }
#pragma GCC diagnostic pop
  } catch (const odeint::odeint_error& e) {
    throw IntegrationFailure(std::string("the stepper gave up: ") + e.what());
  }
}

} // namespace bipedmc::ode
