// Integration driver: one closed-loop DSP simulation on a uniform output grid.
#pragma once

#include <atomic>

#include "control/sliding_mode_controller.hpp"
#include "model/biped_model.hpp"
#include "reference/dsp_reference.hpp"
#include "sim/implementation_config.hpp"
#include "sim/scenario.hpp"
#include "sim/sensor.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// Plant, controller and reference of one run, built from a study and a parameter error.
struct SimulationSetup {
  BipedModel plant;
  BipedModel estimate;
  ControllerConfig controller; ///< with alpha resolved through (21) when the study asks
  Vec3 nu = Vec3::Zero();      ///< max nu_i of (20) along the reference (estimated model)
  DspReference reference;
  ImplementationConfig implementation; ///< sampled-data control, actuators, friction (all off: ideal)
  SensingStream sensing_stream;        ///< key of the sensing noise: (seed, sample index)
};

/// Applies `errors` to the plant or to the estimate according to `mode`.  Throws
/// DesignError when alpha must come from (21) and nu_i >= 1, or the reference is unreachable.
SimulationSetup make_setup(const Scenario& scenario, UncertaintyMode mode, const RelativeErrors& errors);

/// What a simulation keeps after a contact failure (a slip, or a normal force <= 0).  The
/// model holds the contact whatever the forces (ground_mu only checks them), so the motion up
/// to the failure is the same either way.
enum class AfterFailure {
  kEnd,         ///< the series end at the first row where the contact fails (the robot as it runs)
  kHoldContact, ///< the series go on to the end of the DSP as if the contact held (a foot that
                ///< cannot slip nor lift): the uncensored values the worst-case search ranks by;
                ///< SimulationResult::failure_row says where the real contact failed
};

/// Simulates the scenario's own perturbation and initial state; `stream` keys the sensing
/// noise (a plain `bipedmc simulate`: the study's campaign.seed, sample 0); `after` as below.
SimulationResult simulate(const Scenario& scenario, const SensingStream& stream = {},
                          AfterFailure after = AfterFailure::kEnd);

namespace ode {
struct StepperSettings; // sim/integrate_on_grid.hpp
enum class Stepper;     // sim/integrate_on_grid.hpp
} // namespace ode

/// The stepper of the hold intervals of a sampled-data run (src/sim/implementation.md,
/// "Stepper"): Cash-Karp 5(4) with rhs = "reference" (the path before issue #33, whatever
/// `stepper` says); with rhs = "fused" the study's cash_karp, dopri5 or fehlberg78, and for the
/// implicit or fixed-step ones (radau5, the default, rosenbrock4, rk4) the explicit pair chosen
/// on the work-precision diagram of results/sampled_stepper/: Cash-Karp 5(4) under ideal
/// actuators, Dormand-Prince 5(4) with an actuator lag or a rate limit.
ode::Stepper sampled_stepper(const IntegratorConfig& integrator, const ImplementationConfig& implementation);

/// The driver's settings of the study's integrator (stepper, tolerances, step budget, radau5's
/// Jacobian rate and Newton tolerance); no stop request.
ode::StepperSettings stepper_settings(const IntegratorConfig& integrator);

/// Simulates a given setup from a given initial error; never throws on a numerical
/// failure: the result's status and message say what happened.  `cancel` (e.g.
/// &g_stop_signal of exec/stop_signal.hpp), polled at every step, throws ode::Cancelled
/// (sim/integrate_on_grid.hpp) once nonzero: a stopped run is no result.  A slip or a lost
/// contact ends the series at the row that shows it (`after` = kEnd), so that nothing recorded
/// comes from after the failure.
SimulationResult simulate(const SimulationSetup& setup, const InitialStateConfig& initial,
                          const IntegratorConfig& integrator, const std::atomic<int>* cancel = nullptr,
                          AfterFailure after = AfterFailure::kEnd);

} // namespace bipedmc
