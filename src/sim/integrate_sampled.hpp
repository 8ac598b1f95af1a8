// Sampled-data integration driver: x' = f(x, t) with an input that changes only at given
// instants (a controller running at a fixed rate, zero-order hold, a computation delay).
// The plant is integrated interval by interval with an error-controlled explicit pair --
// Cash-Karp 5(4) (the only one before issue #33), Dormand-Prince 5(4) or Fehlberg 7(8)
// (odeint) -- every step shortened to land exactly on the next control instant, command change
// or output time, so no step ever spans a change of the input.  Between events the right-hand
// side is smooth (held torque), not stiff (src/sim/implementation.md); the proposed step size is
// carried from interval to interval, so that where the error control allows a step longer
// than the period each interval is one step (results/sampled_stepper/README.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <boost/numeric/odeint.hpp>

#include "sim/integrate_on_grid.hpp"

namespace bipedmc::ode {

/// The event times of a sampled-data run: control instants t_j = j h and command changes
/// a_j = (j + d) h, j = 0, 1, ... (h the control period, d the delay in periods).
struct SampledSchedule {
  double period = 1e-3;       ///< h [s]
  double delay_periods = 0.0; ///< d, in [0, 10]
  double control_time(long j) const { return static_cast<double>(j) * period; }
  double apply_time(long j) const { return (static_cast<double>(j) + delay_periods) * period; }
};

/// Two event times closer than this are one event [s] (rounding of j h against k dt).
inline constexpr double kEventTolerance = 1e-12;

namespace detail {

/// Forgets the derivative a first-same-as-last controlled stepper (dopri5) keeps from its last
/// step; nothing for the others.
template <class Controlled> auto reset_fsal(Controlled& stepper, int) -> decltype(stepper.reset()) {
  stepper.reset();
}
template <class Controlled> void reset_fsal(Controlled&, long) {}

/// integrate_sampled with the controlled stepper `stepper` (below).
template <class Controlled, class State, class System, class OnControl, class OnApply, class Observer,
          class Breakpoint>
void integrate_sampled_with(Controlled stepper, System& system, const State& x0,
                            const StepperSettings& settings, const Grid& grid,
                            const SampledSchedule& schedule, OnControl& on_control, OnApply& on_apply,
                            Observer& observer, Stats& stats, Breakpoint& next_breakpoint) {
  if (grid.n < 1) return;
  const CountedSystem<State, std::remove_reference_t<System>> counted{system, stats};
  GridLoop<std::remove_reference_t<Observer>> in{grid, settings.max_steps, settings.cancel, stats, observer};
  State x = x0;
  double t = 0.0;
  double dt = std::min({1e-4, grid.dt, schedule.period});
  long j_control = 0, j_apply = 0;
  for (;;) {
    // The events at t.
    bool input_changed = false;
    while (schedule.control_time(j_control) <= t + kEventTolerance) {
      on_control(x, t, j_control);
      ++j_control;
      input_changed = true;
    }
    while (j_apply < j_control && schedule.apply_time(j_apply) <= t + kEventTolerance) {
      on_apply(t, j_apply);
      ++j_apply;
      input_changed = true;
    }
    // A first-same-as-last pair's stored f(x, t) is that of the old input (and the controller
    // may have changed its discrete states in x): computed afresh.
    if (input_changed) reset_fsal(stepper, 0);
    if (grid.time(in.k) <= t + kEventTolerance) {
      in.observe(x);
      if (in.done()) return;
    }
    // Integrate to the next event, landing on it exactly.
    const double target = std::min({schedule.control_time(j_control), schedule.apply_time(j_apply),
                                    grid.time(in.k), next_breakpoint(t)});
    step_to(stepper, counted, x, t, dt, target, in); // lands exactly on the event
  }
}

} // namespace detail

/// Integrates from x0 at t = 0 to the last grid time.  At every event time, in this order:
///   on_control(x, t, j)   control instant j: the controller samples x (and may update the
///                         discrete controller states stored in x, e.g. the integral of e);
///   on_apply(t, j)        command j takes effect (after on_control(.., j), never before);
///   observer(x, t, row)   output row `row` at its grid time t (the input applied at t is
///                         the one after the events at t).
/// The system f(x, dxdt, t) sees the input set by the events.  Step checks, cancellation
/// and statistics as in ode::integrate_on_grid.  settings.stepper chooses the pair, with
/// settings.abs_tol and rel_tol: kCashKarp (Cash-Karp 5(4)), kDopri5 (Dormand-Prince 5(4),
/// its first-same-as-last derivative recomputed after every control instant and command
/// change) or kFehlberg78 (Fehlberg 7(8)); any other is refused (std::invalid_argument).
/// next_breakpoint(t) names the first time after t (> t + kEventTolerance; +inf: none) where the
/// right-hand side has a kink between events (an actuator's ramp ending, ActuatorSegment::
/// next_kink): the steps land on it too, so that no step spans a kink.
template <class State, class System, class OnControl, class OnApply, class Observer, class Breakpoint>
void integrate_sampled(System&& system, const State& x0, const StepperSettings& settings, const Grid& grid,
                       const SampledSchedule& schedule, OnControl&& on_control, OnApply&& on_apply,
                       Observer&& observer, Stats& stats, Breakpoint&& next_breakpoint) {
  namespace odeint = boost::numeric::odeint;
  const double atol = settings.abs_tol, rtol = settings.rel_tol;
  try {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
    switch (settings.stepper) {
    case Stepper::kCashKarp:
      detail::integrate_sampled_with(
          odeint::make_controlled(atol, rtol, odeint::runge_kutta_cash_karp54<State>()), system, x0, settings,
          grid, schedule, on_control, on_apply, observer, stats, next_breakpoint);
      return;
    case Stepper::kDopri5:
      detail::integrate_sampled_with(odeint::make_controlled(atol, rtol, odeint::runge_kutta_dopri5<State>()),
                                     system, x0, settings, grid, schedule, on_control, on_apply, observer,
                                     stats, next_breakpoint);
      return;
    case Stepper::kFehlberg78:
      detail::integrate_sampled_with(
          odeint::make_controlled(atol, rtol, odeint::runge_kutta_fehlberg78<State>()), system, x0, settings,
          grid, schedule, on_control, on_apply, observer, stats, next_breakpoint);
      return;
    default: throw std::invalid_argument("the sampled-data driver runs cash_karp, dopri5 or fehlberg78");
    }
#pragma GCC diagnostic pop
  } catch (const odeint::odeint_error& e) {
    throw IntegrationFailure(std::string("the stepper gave up: ") + e.what());
  }
}

/// integrate_sampled without breakpoints between the events.
template <class State, class System, class OnControl, class OnApply, class Observer>
void integrate_sampled(System&& system, const State& x0, const StepperSettings& settings, const Grid& grid,
                       const SampledSchedule& schedule, OnControl&& on_control, OnApply&& on_apply,
                       Observer&& observer, Stats& stats) {
  integrate_sampled(system, x0, settings, grid, schedule, on_control, on_apply, observer, stats,
                    [](double) { return std::numeric_limits<double>::infinity(); });
}

} // namespace bipedmc::ode
