#include "sim/simulate.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "control/lyapunov_design.hpp"
#include "model/actuation.hpp"
#include "model/kinematics.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/closed_loop.hpp"
#include "sim/fast_path_switches.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/fused_hold.hpp"
#include "sim/fused_model.hpp"
#include "sim/fused_recorder.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/integrate_sampled.hpp"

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
  case SimStatus::kSlip: return "slip";
  case SimStatus::kDesignUnreachable: return "design_unreachable";
  }
  return "unknown";
}

SimulationSetup make_setup(const Scenario& study, UncertaintyMode mode, const RelativeErrors& errors) {
  const BipedParams varied = perturbed(study.robot, errors);
  const bool model_error = mode == UncertaintyMode::kModelError;
  SimulationSetup setup{make_model(model_error ? study.robot : varied),
                        make_model(model_error ? varied : study.robot),
                        study.controller,
                        Vec3::Zero(),
                        DspReference(study.reference),
                        study.implementation,
                        SensingStream{}};
  // The estimated model must reach the reference only where alpha is designed from it, (21).
  const bool design = study.controller.alpha_from_epsilon;
  // rhs = "fused": C_hat of the fused model at the estimate's algebraic inverse kinematics
  // (sim/fused_model.hpp), the same nu to rounding, the same reachability decisions and messages.
  const Reach reach = design ? Reach::kRequired : Reach::kSkipUnreachable;
  setup.nu = study.integrator.rhs == "fused"
                 ? max_nu_along_reference_fused(setup.estimate, study.controller, setup.reference, 101, reach)
                 : max_nu_along_reference(setup.estimate, study.controller, setup.reference, 101, reach);
  if (!setup.nu.allFinite()) {
    throw DesignError(DesignError::Kind::kInfeasible, "nu of (20) is not finite for this model (overflow)");
  }
  if (design) {
    setup.controller.alpha = alpha_from_nu(setup.nu, study.controller.epsilon, study.controller.alpha_safety);
  }
  return setup;
}

namespace {

/// The fused right-hand side as a system of integrate_on_grid with a batched evaluation
/// (radau5::HasBatch): f(x, dxdt, t) is FusedClosedLoop::rhs, f.batch(..) its rhs_batch.
struct FusedBatchSystem {
  /// The state is (p, ṗ, ∫e) with p' = ṗ and (∫e)' = p - p_d(t) exactly: radau5 solves its
  /// stage systems through 3 x 3 Schur complements (src/sim/radau5_stage_solver.hpp).
  static constexpr int kTrackingBlock = kNumCoords;
  const FusedClosedLoop& fused;
  LoopWorkspace& ws;
  /// One state, as a batch of one: a pair of lanes with one used is still cheaper than the
  /// scalar fused_rhs (results/performance.md, step 5), and the same bits.
  void operator()(const State& x, State& dxdt, double t) const {
    int attempted = 0;
    fused.rhs_batch(&x, &dxdt, &t, 1, ws, &attempted);
  }
  void batch(const State* x, State* dxdt, const double* t, int n, int& attempted) const {
    fused.rhs_batch(x, dxdt, t, n, ws, &attempted);
  }
};

/// The scalar fused right-hand side, for the baseline of the batches (set_fused_batching):
/// the same tracking structure, so that both solve the same stage systems the same way.
struct FusedScalarSystem {
  static constexpr int kTrackingBlock = kNumCoords;
  const FusedClosedLoop& fused;
  LoopWorkspace& ws;
  void operator()(const State& x, State& dxdt, double t) const { fused.rhs(x, dxdt, t, ws); }
};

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

} // namespace

ode::Stepper sampled_stepper(const IntegratorConfig& integrator, const ImplementationConfig& implementation) {
  if (integrator.rhs != "fused") return ode::Stepper::kCashKarp;
  if (integrator.stepper == "cash_karp" || integrator.stepper == "dopri5" ||
      integrator.stepper == "fehlberg78")
    return stepper_of(integrator.stepper);
  // The default, by results/sampled_stepper/README.md: under an ideal actuator the right-hand
  // side of an interval is the autonomous plant, one step spans the period at any tolerance
  // down to 1e-11, and the cheapest step wins: Cash-Karp's 6 stages against Dormand-Prince's
  // 7 (its first-same-as-last stage recomputed at every instant).  With an actuator lag or a
  // rate limit the torque moves within the interval and the steps shorten; there dopri5 needs
  // fewer stages for the same error.
  return implementation.actuator_dynamics() ? ode::Stepper::kDopri5 : ode::Stepper::kCashKarp;
}

namespace {

/// The control law at control instant j from what the sensors measure (src/sim/implementation.md,
/// "Sensing"): the true configuration by inverse kinematics, the sensors' theta_m and
/// theta_dot_m, from them p_m = task_coordinates(theta_m) and p_dot_m = R(theta_m) theta_dot_m
/// (the plant's geometry: the controller knows its own links), the discrete integral of
/// e_m = p_m - p_d updated, and the law (14)-(18) evaluated at the measured state; T receives
/// its torque.  A channel without error keeps the true value bit for bit (p from the state when
/// theta is exact).  With `fused` (the fused path) the configuration and the law come from the
/// fused model (FusedClosedLoop::fused_configuration, fused_law_at; pt their scratch) wherever it
/// applies, else from the reference (ClosedLoop::control, SlidingModeController::compute, ws),
/// which alone it is with fused == nullptr, as before issue #33.
void control_from_measurement(const ClosedLoop& loop, const FusedClosedLoop* fused, Sensor& sensor, State& x,
                              double t, long j, double h, LoopWorkspace& ws, FusedPoint& pt, const Vec5*& T) {
  // The true configuration the sensors read: the fused evaluation at x where it applies (its
  // algebraic inverse kinematics, theta on the reference's branches, theta_dot of (8)), else the
  // reference's (with its checks of the state and its failures).
  LoopSnapshot& s = ws.snap;
  const bool fast = fused != nullptr && fused->fused_configuration(x, pt);
  Vec5 theta, theta_dot;
  Vec3 p, p_dot;
  const ReferencePoint* ref = nullptr;
  if (fast) {
    p = Eigen::Map<const Vec3>(x.data() + kStateP);
    p_dot = Eigen::Map<const Vec3>(x.data() + kStatePdot);
    theta = fused::link_angles(pt.tr, loop.plant().params.L, p);
    theta_dot = pt.w;
    pt.ref = loop.reference().at(t);
    ref = &pt.ref;
  } else {
    loop.control(x, t, ws); // the true theta, theta_dot (and the checks of the state)
    p = s.p;
    p_dot = s.p_dot;
    theta = s.theta;
    theta_dot = s.theta_dot;
    ref = &s.ref;
  }
  const ReferencePoint r = *ref; // pt is overwritten by the law below
  const Measurement m = sensor.measure(j, theta, theta_dot);
  const BipedParams& geometry = loop.plant().params;
  if (!m.theta_exact) p = task_coordinates(geometry, m.theta);
  if (!m.theta_exact || !m.theta_dot_exact) p_dot = task_jacobian(geometry, m.theta) * m.theta_dot;
  if (j > 0) {
    const Vec3 e = p - r.p;
    for (int i = 0; i < kNumCoords; ++i)
      x[kStateEint + i] += h * e[i];
  }
  const Eigen::Map<const Vec3> e_int(x.data() + kStateEint);
  // The law at the measured state: fused (fused_law_at), else the reference controller.
  if (fast && fused->fused_law_at(m.theta, m.theta_dot, p, p_dot, e_int, t, pt)) {
    T = &pt.T;
    return;
  }
  const ControllerInput in{m.theta, m.theta_dot, p, p_dot, e_int, r};
  loop.controller().compute(in, ws.controller, s.control);
  if (!s.control.T.allFinite()) throw_non_finite("controller torque T", t);
  T = &s.control.T;
}

/// Sampled-data control (src/sim/implementation.md): the control law at t_j = j h from the
/// sampled state, its actuator command saturated, held and applied delay h later through the
/// actuators' lag and rate limit; the integral of e a discrete state,
///   e_int(t_0) = 0,  e_int(t_j) = e_int(t_{j-1}) + h e(t_j),
/// constant between the instants.  Before the first delayed command arrives the actuators
/// hold the command computed at t = 0 (the controller ran before the phase began).
/// `fused` (the fused path, else nullptr) evaluates the law at the instants without sensing
/// (FusedClosedLoop::fused_point_held; the reference ClosedLoop::control where it refuses the
/// state, with its failures); `rhs` the hold intervals, `recorder` the output rows.
template <class Rhs, class Recorder>
void simulate_sampled(const ClosedLoop& loop, const FusedClosedLoop* fused, const ImplementationConfig& impl,
                      const SensingStream& stream, const Rhs& rhs, const State& x0,
                      const ode::StepperSettings& settings, const ode::Grid& grid, Recorder& recorder,
                      LoopWorkspace& ws, ode::Stats& stats) {
  const double h = impl.period();
  ActuatorSegment segment;
  segment.lag = impl.actuator_lag;
  segment.rate = impl.rate_limit;
  ws.hold = &segment;
  // Commands computed and not yet applied: at most ceil(delay) + 1 <= 11.
  constexpr long kPending = 12;
  std::array<Vec6, kPending> pending{};
  const bool sensing = impl.sensing();
  Sensor sensor(impl, stream);
  FusedPoint pt;
  const auto on_control = [&](State& x, double t, long j) {
    const Vec5* T = &ws.snap.control.T;
    if (sensing) {
      control_from_measurement(loop, fused, sensor, x, t, j, h, ws, pt, T);
    } else {
      if (j > 0) {
        const Vec3 e = Eigen::Map<const Vec3>(x.data() + kStateP) - loop.reference().at(t).p;
        for (int i = 0; i < kNumCoords; ++i)
          x[kStateEint + i] += h * e[i];
      }
      if (fused != nullptr && fused->fused_point_held(x, t, segment, pt)) {
        T = &pt.T; // the law (14)-(18) at x(t_j); its plant part is not used
      } else {
        loop.control(x, t, ws);
      }
    }
    const Vec6 command = saturate(actuator_from_generalized(*T), impl.torque_limit);
    pending[static_cast<std::size_t>(j % kPending)] = command;
    if (j == 0) {
      segment.command = command;
      segment.start = command;
      segment.t0 = 0.0;
    }
  };
  const auto on_apply = [&](double t, long j) {
    segment.start = segment.output(t);
    segment.command = pending[static_cast<std::size_t>(j % kPending)];
    segment.t0 = t;
  };
  // The fused path also lands its steps on the actuators' kinks (the end of a rate-limited
  // ramp, ActuatorSegment::next_kink; results/sampled_stepper/README.md); the reference path
  // steps over them as before issue #33.
  const auto next_kink = [&](double t) {
    return fused != nullptr ? segment.next_kink(t, ode::kEventTolerance)
                            : std::numeric_limits<double>::infinity();
  };
  try {
    ode::integrate_sampled(rhs, x0, settings, grid, ode::SampledSchedule{h, impl.delay}, on_control, on_apply,
                           recorder, stats, next_kink);
  } catch (...) {
    ws.hold = nullptr;
    throw;
  }
  ws.hold = nullptr;
}

/// The first output row where the contact fails, as the robot runs on a ground of friction
/// `mu` (0: unlimited): a foot with F_y <= 0 (status contact_lost) or, before that, a foot with
/// |F_x| > mu F_y (status slip), rear foot first within a row.  Sets the status, the message,
/// failure_row and, for a slip, where it began; leaves an ok run with no such row as it is.
/// The rows after it are what the model computes with the contact held (a foot that pulls on
/// the floor or does not slide): not the robot's motion.
void check_contact(double mu, SimulationResult& r) {
  for (int k = 0; k < r.t.size(); ++k) {
    const Vec2 feet[2] = {r.grf_rear.row(k).transpose(), r.grf_front.row(k).transpose()};
    for (int f = 0; f < 2; ++f) {
      const Vec2& F = feet[f];
      if (!(F.y() > 0.0)) {
        const double fy_min = std::min(feet[0].y(), feet[1].y());
        std::ostringstream msg;
        msg << "normal force " << fy_min << " N <= 0 at the "
            << (feet[0].y() <= feet[1].y() ? "rear" : "front") << " foot at t = " << r.t[k] << " s";
        r.status = SimStatus::kContactLost;
        r.message = msg.str();
        r.failure_row = k;
        return;
      }
      const double ratio = std::abs(F.x()) / F.y();
      if (mu > 0.0 && ratio > mu) {
        std::ostringstream msg;
        msg << "slip at the " << (f == 0 ? "rear" : "front") << " foot at t = " << r.t[k]
            << " s: |F_x| / F_y = " << ratio << " > ground_mu = " << mu;
        r.status = SimStatus::kSlip;
        r.message = msg.str();
        r.failure_row = k;
        r.slip_time = r.t[k];
        r.slip_foot = f;
        r.slip_ratio = ratio;
        return;
      }
    }
  }
}

} // namespace

ode::StepperSettings stepper_settings(const IntegratorConfig& cfg) {
  return {stepper_of(cfg.stepper), cfg.abs_tol, cfg.rel_tol,       cfg.dt_fixed,
          cfg.max_steps,           nullptr,     cfg.jacobian_rate, cfg.newton_tolerance};
}

SimulationResult simulate(const SimulationSetup& setup, const InitialStateConfig& initial,
                          const IntegratorConfig& integrator, const std::atomic<int>* cancel,
                          AfterFailure after) {
  const auto start = std::chrono::steady_clock::now();
  SimulationResult r;
  r.true_params = setup.plant.params;
  r.estimate_params = setup.estimate.params;
  r.controller = setup.controller;
  r.nu = setup.nu;

  const SlidingModeController controller(setup.estimate, setup.controller);
  const ImplementationConfig& impl = setup.implementation;
  r.torque_limit = impl.torque_limit;
  const ClosedLoop loop(setup.plant, controller, setup.reference, &impl);
  const ReferencePoint r0 = setup.reference.at(0.0);
  State x{};
  // int e(0): 0 (the paper's) or the value with s(0) = 0 ([controller] integral_start).
  const Vec3 e_int0 = initial_error_integral(setup.controller, initial.p_error, initial.p_dot_error);
  for (int i = 0; i < kNumCoords; ++i) {
    x[kStateP + i] = r0.p[i] + initial.p_error[i];
    x[kStatePdot + i] = r0.p_dot[i] + initial.p_dot_error[i];
    x[kStateEint + i] = e_int0[i];
  }

  ode::StepperSettings settings = stepper_settings(integrator);
  settings.cancel = cancel;
  const ode::Grid grid{output_count(setup.reference.duration(), integrator), integrator.dt_output};
  LoopWorkspace ws;
  BipedRecorder recorder(loop, ws, r, grid.n);
  ode::Stats stats;
  const auto rhs = [&](const State& xs, State& dxdt, double t) { loop.rhs(xs, dxdt, t, ws); };
  try {
    if (impl.sampled()) {
      // The hold intervals (src/sim/implementation.md, "Stepper"): rhs = "reference" is the path
      // before issue #33 (the reference right-hand side, Cash-Karp 5(4)); "fused" the plant
      // alone in one pass (sim/fused_hold.hpp) with the study's explicit pair or the default.
      // The law at the instants and the output rows from the fused model too (FusedClosedLoop::
      // fused_point_held; set_fused_rows(false) records them with the reference).
      settings.stepper = sampled_stepper(integrator, impl);
      if (integrator.rhs == "fused") {
        const FusedHoldPlant hold(loop);
        const FusedClosedLoop fused(loop);
        const auto fused_rhs = [&](const State& xs, State& dxdt, double t) { hold.rhs(xs, dxdt, t, ws); };
        if (fused_rows()) {
          FusedRecorder fused_recorder(fused, recorder, &ws);
          simulate_sampled(loop, &fused, impl, setup.sensing_stream, fused_rhs, x, settings, grid,
                           fused_recorder, ws, stats);
        } else {
          simulate_sampled(loop, &fused, impl, setup.sensing_stream, fused_rhs, x, settings, grid, recorder,
                           ws, stats);
        }
      } else {
        simulate_sampled(loop, nullptr, impl, setup.sensing_stream, rhs, x, settings, grid, recorder, ws,
                         stats);
      }
    } else if (integrator.rhs == "fused" && FusedClosedLoop::covers(loop)) {
      // The same derivative in one pass (sim/fused_closed_loop.hpp), and the output rows from
      // the same quantities (sim/fused_recorder.hpp).
      const FusedClosedLoop fused(loop);
      FusedRecorder fused_recorder(fused, recorder);
      const auto integrate = [&](auto& system) {
        if (fused_rows()) {
          ode::integrate_on_grid(system, x, settings, grid, fused_recorder, stats);
        } else {
          ode::integrate_on_grid(system, x, settings, grid, recorder, stats);
        }
      };
      // (In the BIPEDMC_ISA = x86-64-v3 build the scalar system is contracted by the optimiser
      // and differs from the lanes at rounding level: there the switch, a benchmark baseline,
      // changes results in the last bits; fused_closed_loop.md, section 6.)
      const bool batches = fused_batching();
      if (batches) {
        // radau5 hands it several states at once (FusedClosedLoop::rhs_batch): the same bits
        // (generic build).
        FusedBatchSystem system{fused, ws};
        integrate(system);
      } else {
        FusedScalarSystem system{fused, ws};
        integrate(system);
      }
    } else {
      ode::integrate_on_grid(rhs, x, settings, grid, recorder, stats);
    }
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

  // A slip or a lost contact ends the series at the row that shows it (kEnd): nothing recorded
  // comes from after the failure.
  if (r.status == SimStatus::kOk) check_contact(impl.ground_mu, r);
  if (r.failure_row >= 0 && after == AfterFailure::kEnd)
    truncate_rows(r, static_cast<int>(r.failure_row) + 1);
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

SimulationResult simulate(const Scenario& scenario, const SensingStream& stream, AfterFailure after) {
  SimulationSetup setup = make_setup(scenario, scenario.perturbation.mode, scenario.perturbation.errors);
  setup.sensing_stream = stream;
  return simulate(setup, scenario.initial, scenario.integrator, nullptr, after);
}

} // namespace bipedmc
