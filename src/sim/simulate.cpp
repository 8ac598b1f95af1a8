#include "sim/simulate.hpp"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "control/lyapunov_design.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/closed_loop.hpp"
#include "sim/integrate_on_grid.hpp"

namespace bipedmc {

const char* to_string(SimStatus status) {
  switch (status) {
  case SimStatus::kOk: return "ok";
  case SimStatus::kUnreachable: return "unreachable";
  case SimStatus::kSingular: return "singular";
  case SimStatus::kIntegrationFailed: return "integration_failed";
  case SimStatus::kContactLost: return "contact_lost";
  case SimStatus::kDesignInfeasible: return "design_infeasible";
  case SimStatus::kNumerical: return "numerical";
  }
  return "unknown";
}

SimulationSetup make_setup(const Scenario& study, UncertaintyMode mode, const RelativeErrors& errors) {
  const BipedParams varied = perturbed(study.robot, errors);
  const bool model_error = mode == UncertaintyMode::kModelError;
  SimulationSetup setup{make_model(model_error ? study.robot : varied),
                        make_model(model_error ? varied : study.robot), study.controller, Vec3::Zero(),
                        DspReference(study.reference)};
  // The estimated model must reach the reference only where alpha is designed from it, (21).
  const bool design = study.controller.alpha_from_epsilon;
  setup.nu = max_nu_along_reference(setup.estimate, study.controller, setup.reference, 101,
                                    design ? Reach::kRequired : Reach::kSkipUnreachable);
  if (!setup.nu.allFinite()) {
    throw DesignError(DesignError::Kind::kInfeasible, "nu of (20) is not finite for this model (overflow)");
  }
  if (design) {
    setup.controller.alpha = alpha_from_nu(setup.nu, study.controller.epsilon, study.controller.alpha_safety);
  }
  return setup;
}

namespace {

/// Rows of the uniform output grid (output_row_count); the study refuses more than
/// integrator.max_output_rows, so the count fits an int.
int output_count(double duration, const IntegratorConfig& integrator) {
  return static_cast<int>(output_row_count(duration, integrator));
}

/// The study's stepper name as the driver's choice (the study file admits only these).
ode::Stepper stepper_of(const std::string& name) {
  if (name == "dopri5") return ode::Stepper::kDopri5;
  if (name == "cash_karp") return ode::Stepper::kCashKarp;
  if (name == "fehlberg78") return ode::Stepper::kFehlberg78;
  if (name == "rosenbrock4") return ode::Stepper::kRosenbrock4;
  if (name == "rk4") return ode::Stepper::kRk4;
  if (name == "radau5") return ode::Stepper::kRadau5;
  throw std::invalid_argument("unknown stepper '" + name + "'");
}

ode::StepperSettings stepper_settings(const IntegratorConfig& cfg) {
  return {stepper_of(cfg.stepper), cfg.abs_tol, cfg.rel_tol, cfg.dt_fixed, cfg.max_steps, nullptr};
}

} // namespace

SimulationResult simulate(const SimulationSetup& setup, const InitialStateConfig& initial,
                          const IntegratorConfig& integrator, const std::atomic<int>* cancel) {
  const auto start = std::chrono::steady_clock::now();
  SimulationResult r;
  r.true_params = setup.plant.params;
  r.estimate_params = setup.estimate.params;
  r.controller = setup.controller;
  r.nu = setup.nu;

  const SlidingModeController controller(setup.estimate, setup.controller);
  const ClosedLoop loop(setup.plant, controller, setup.reference);
  const ReferencePoint r0 = setup.reference.at(0.0);
  State x{};
  for (int i = 0; i < kNumCoords; ++i) {
    x[kStateP + i] = r0.p[i] + initial.p_error[i];
    x[kStatePdot + i] = r0.p_dot[i] + initial.p_dot_error[i];
    x[kStateEint + i] = 0.0;
  }

  ode::StepperSettings settings = stepper_settings(integrator);
  settings.cancel = cancel;
  const ode::Grid grid{output_count(setup.reference.duration(), integrator), integrator.dt_output};
  LoopWorkspace ws;
  BipedRecorder recorder(loop, ws, r, grid.n);
  ode::Stats stats;
  try {
    ode::integrate_on_grid([&](const State& xs, State& dxdt, double t) { loop.rhs(xs, dxdt, t, ws); }, x,
                           settings, grid, recorder, stats);
  } catch (const SimulationFailure& failure) {
    r.status = failure.status();
    r.message = failure.what();
  } catch (const ode::IntegrationFailure& failure) {
    r.status = SimStatus::kIntegrationFailed;
    r.message = failure.what();
  }
  r.steps = stats.steps;
  r.rhs_evaluations = stats.rhs_evaluations;
  recorder.truncate();

  if (r.status == SimStatus::kOk) {
    for (int k = 0; k < r.t.size(); ++k) {
      const double fy_min = std::min(r.grf_rear(k, 1), r.grf_front(k, 1));
      if (!(fy_min > 0.0)) {
        std::ostringstream msg;
        msg << "normal force " << fy_min << " N <= 0 at the "
            << (r.grf_rear(k, 1) <= r.grf_front(k, 1) ? "rear" : "front") << " foot at t = " << r.t[k]
            << " s";
        r.status = SimStatus::kContactLost;
        r.message = msg.str();
        break;
      }
    }
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

SimulationResult simulate(const Scenario& scenario) {
  const SimulationSetup setup =
      make_setup(scenario, scenario.perturbation.mode, scenario.perturbation.errors);
  return simulate(setup, scenario.initial, scenario.integrator);
}

} // namespace bipedmc
