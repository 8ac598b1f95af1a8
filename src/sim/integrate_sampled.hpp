// Sampled-data integration driver: x' = f(x, t) with an input that changes only at given
// instants (a controller running at a fixed rate, zero-order hold, a computation delay).
// The plant is integrated interval by interval with an error-controlled Cash-Karp 5(4)
// (odeint), every step shortened to land exactly on the next control instant, command
// change or output time; the stepper starts afresh after each event, so no step ever spans
// a change of the input.  Between events the right-hand side is smooth (held torque), not
// stiff: the explicit stepper takes a few steps per period (src/sim/implementation.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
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

/// Integrates from x0 at t = 0 to the last grid time.  At every event time, in this order:
///   on_control(x, t, j)   control instant j: the controller samples x (and may update the
///                         discrete controller states stored in x, e.g. the integral of e);
///   on_apply(t, j)        command j takes effect (after on_control(.., j), never before);
///   observer(x, t, row)   output row `row` at its grid time t (the input applied at t is
///                         the one after the events at t).
/// The system f(x, dxdt, t) sees the input set by the events.  Step checks, cancellation
/// and statistics as in ode::integrate_on_grid; settings.stepper is not used (Cash-Karp 5(4)
/// with settings.abs_tol, rel_tol).
template <class State, class System, class OnControl, class OnApply, class Observer>
void integrate_sampled(System&& system, const State& x0, const StepperSettings& settings, const Grid& grid,
                       const SampledSchedule& schedule, OnControl&& on_control, OnApply&& on_apply,
                       Observer&& observer, Stats& stats) {
  namespace odeint = boost::numeric::odeint;
  if (grid.n < 1) return;
  const detail::CountedSystem<State, std::remove_reference_t<System>> counted{system, stats};
  detail::GridLoop<std::remove_reference_t<Observer>> in{grid, settings.max_steps, settings.cancel, stats,
                                                         observer};
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
  auto stepper =
      odeint::make_controlled(settings.abs_tol, settings.rel_tol, odeint::runge_kutta_cash_karp54<State>());
  State x = x0;
  double t = 0.0;
  double dt = std::min({1e-4, grid.dt, schedule.period});
  long j_control = 0, j_apply = 0;
  try {
    for (;;) {
      // The events at t.
      while (schedule.control_time(j_control) <= t + kEventTolerance) {
        on_control(x, t, j_control);
        ++j_control;
      }
      while (j_apply < j_control && schedule.apply_time(j_apply) <= t + kEventTolerance) {
        on_apply(t, j_apply);
        ++j_apply;
      }
      if (grid.time(in.k) <= t + kEventTolerance) {
        in.observe(x);
        if (in.done()) return;
      }
      // Integrate to the next event, landing on it exactly.
      const double target =
          std::min({schedule.control_time(j_control), schedule.apply_time(j_apply), grid.time(in.k)});
      detail::step_to(stepper, counted, x, t, dt, target, in); // lands exactly on the event
    }
  } catch (const odeint::odeint_error& e) {
    throw IntegrationFailure(std::string("the stepper gave up: ") + e.what());
  }
#pragma GCC diagnostic pop
}

} // namespace bipedmc::ode
