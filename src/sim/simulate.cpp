#include "sim/simulate.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include <boost/numeric/odeint.hpp>
#include <Eigen/Cholesky>

#include "control/lyapunov_design.hpp"
#include "model/actuation.hpp"
#include "model/contact.hpp"
#include "sim/closed_loop.hpp"

namespace bipedmc {

namespace odeint = boost::numeric::odeint;

const char* to_string(SimStatus status) {
  switch (status) {
  case SimStatus::kOk: return "ok";
  case SimStatus::kUnreachable: return "unreachable";
  case SimStatus::kSingular: return "singular";
  case SimStatus::kIntegrationFailed: return "integration_failed";
  case SimStatus::kContactLost: return "contact_lost";
  case SimStatus::kDesignInfeasible: return "design_infeasible";
  }
  return "unknown";
}

SimulationSetup make_setup(const StudyConfig& study, UncertaintyMode mode, const RelativeErrors& errors) {
  const BipedParams varied = perturbed(study.robot, errors);
  const bool model_error = mode == UncertaintyMode::kModelError;
  SimulationSetup setup{make_model(model_error ? study.robot : varied),
                        make_model(model_error ? varied : study.robot), study.controller, Vec3::Zero(),
                        DspReference(study.reference)};
  setup.nu = max_nu_along_reference(setup.estimate, study.controller, setup.reference);
  if (study.controller.alpha_from_epsilon) {
    setup.controller.alpha = alpha_from_nu(setup.nu, study.controller.epsilon, study.controller.alpha_safety);
  }
  return setup;
}

namespace {

int output_count(const StudyConfig& study) {
  return static_cast<int>(std::floor(study.reference.duration / study.integrator.dt_output + 1e-9)) + 1;
}

void allocate(SimulationResult& r, int n) {
  r.t.resize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T}) s->resize(n, kNumLinks);
  r.tau.resize(n, kNumActuators);
  for (Series* s : {&r.p, &r.p_dot, &r.p_ref, &r.p_dot_ref, &r.e, &r.s}) s->resize(n, kNumCoords);
  for (Series* s : {&r.lambda, &r.grf_rear, &r.grf_front}) s->resize(n, 2);
  r.mu_required.resize(n);
  r.delta_D.resize(n, kNumLinks);
  for (Series* s : {&r.C_delta_D, &r.switching_gain, &r.K_diag, &r.K_coupling}) s->resize(n, kNumCoords);
}

void truncate(SimulationResult& r, int n) {
  r.t.conservativeResize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T, &r.tau, &r.p, &r.p_dot, &r.p_ref, &r.p_dot_ref,
                    &r.e, &r.s, &r.lambda, &r.grf_rear, &r.grf_front, &r.delta_D, &r.C_delta_D,
                    &r.switching_gain, &r.K_diag, &r.K_coupling}) {
    s->conservativeResize(n, s->cols());
  }
  r.mu_required.conservativeResize(n);
}

/// Evaluates the loop at an output time and stores every reported quantity in row k.
void record(const ClosedLoop& loop, const State& x, double t, int k, LoopWorkspace& ws, SimulationResult& r) {
  loop.evaluate(x, t, ws);
  const LoopSnapshot& s = ws.snap;
  const BipedModel& plant = loop.plant();
  const Vec5 theta_ddot = joint_acceleration(ws.plant, s.theta_dot, s.p_ddot);
  const Vec2 lambda = constraint_force(ws.plant, s.p_dot, s.control.T);
  const Vec2 a_com = com_acceleration(plant, s.theta, s.theta_dot, theta_ddot);
  const Vec2 rear = rear_ground_reaction(plant, a_com, lambda);
  r.t[k] = t;
  r.theta.row(k) = s.theta.transpose();
  r.theta_dot.row(k) = s.theta_dot.transpose();
  r.theta_ddot.row(k) = theta_ddot.transpose();
  r.T.row(k) = s.control.T.transpose();
  r.tau.row(k) = actuator_from_generalized(s.control.T).transpose();
  r.p.row(k) = s.p.transpose();
  r.p_dot.row(k) = s.p_dot.transpose();
  r.p_ref.row(k) = s.ref.p.transpose();
  r.p_dot_ref.row(k) = s.ref.p_dot.transpose();
  r.e.row(k) = s.control.e.transpose();
  r.s.row(k) = s.control.s.transpose();
  r.lambda.row(k) = lambda.transpose();
  r.grf_front.row(k) = lambda.transpose();
  r.grf_rear.row(k) = rear.transpose();
  r.mu_required[k] = std::max(friction_ratio(rear), friction_ratio(lambda));

  // Lyapunov diagnostics: T* = C^-(u - B p_dot) + H with the true model, K = C C_hat^-.
  const Mat35& C = ws.plant.C;
  const Mat35& C_hat = ws.controller.model_hat.C;
  const Vec5 T_star = pseudo_inverse_apply(C, s.control.u - ws.plant.B * s.p_dot) + ws.plant.h;
  const Vec5 delta_D = s.control.T_eq - T_star;
  const Mat3 CCt_hat = C_hat * C_hat.transpose();
  const Mat3 K = C * C_hat.transpose() * CCt_hat.llt().solve(Mat3::Identity());
  r.delta_D.row(k) = delta_D.transpose();
  r.C_delta_D.row(k) = (C * delta_D).transpose();
  const Vec3 gain = s.control.C_eta + loop.controller().config().sigma;
  r.switching_gain.row(k) = gain.transpose();
  for (int i = 0; i < kNumCoords; ++i) {
    r.K_diag(k, i) = K(i, i);
    r.K_coupling(k, i) = K.row(i).cwiseAbs().dot(gain.transpose()) - std::abs(K(i, i)) * gain[i];
  }
}

bool finite(const State& x) {
  for (double v : x) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

/// Integrates from x at t = 0 and records every output time; `k` counts the rows recorded
/// so far, also when a SimulationFailure (a numerical failure) unwinds out of here.
void integrate(const StudyConfig& study, const ClosedLoop& loop, State x, LoopWorkspace& ws, SimulationResult& r,
               int& k) {
  const IntegratorConfig& cfg = study.integrator;
  const int n = output_count(study);
  long rhs_count = 0;
  auto system = [&](const State& xs, State& dxdt, double t) {
    ++rhs_count;
    loop.rhs(xs, dxdt, t, ws);
  };
  auto check = [&](const State& xs, double t) {
    if (!finite(xs)) {
      std::ostringstream msg;
      msg << "non-finite state at t = " << t << " s";
      throw SimulationFailure(SimStatus::kIntegrationFailed, msg.str());
    }
    if (r.steps > cfg.max_steps) {
      std::ostringstream msg;
      msg << "step budget of " << cfg.max_steps << " steps exhausted at t = " << t << " s";
      throw SimulationFailure(SimStatus::kIntegrationFailed, msg.str());
    }
  };
  k = 0;
  struct CountGuard { // keep the counters even when a failure unwinds the stack
    long& src;
    long& dst;
    ~CountGuard() { dst = src; }
  } guard{rhs_count, r.rhs_evaluations};

  if (cfg.stepper == "rk4") {
    const long substeps = std::max(1L, std::lround(cfg.dt_output / cfg.dt_fixed));
    const double h = cfg.dt_output / static_cast<double>(substeps);
    odeint::runge_kutta4<State> rk4;
    record(loop, x, 0.0, k, ws, r);
    ++k;
    for (; k < n; ++k) {
      const double t0 = (k - 1) * cfg.dt_output;
      for (long j = 0; j < substeps; ++j) {
        rk4.do_step(system, x, t0 + j * h, h);
        ++r.steps;
        check(x, t0 + (j + 1) * h);
      }
      record(loop, x, k * cfg.dt_output, k, ws, r);
    }
    return;
  }

  // Error-controlled Dormand-Prince 5(4) with dense output: the output grid is read off
  // the interpolant, the step size is left to the error control.
  auto stepper = odeint::make_dense_output(cfg.abs_tol, cfg.rel_tol, odeint::runge_kutta_dopri5<State>());
  stepper.initialize(x, 0.0, std::min(1e-4, cfg.dt_output));
  record(loop, x, 0.0, k, ws, r);
  ++k;
  State xk;
  while (k < n) {
    const double tk = k * cfg.dt_output;
    while (stepper.current_time() < tk) {
      stepper.do_step(system);
      ++r.steps;
      check(stepper.current_state(), stepper.current_time());
      if (!(stepper.current_time_step() > 1e-14)) {
        std::ostringstream msg;
        msg << "step size underflow (" << stepper.current_time_step() << " s) at t = " << stepper.current_time()
            << " s";
        throw SimulationFailure(SimStatus::kIntegrationFailed, msg.str());
      }
    }
    stepper.calc_state(tk, xk);
    record(loop, xk, tk, k, ws, r);
    ++k;
  }
}

} // namespace

SimulationResult simulate(const StudyConfig& study, const SimulationSetup& setup, const InitialStateConfig& initial) {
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

  const int n = output_count(study);
  allocate(r, n);
  LoopWorkspace ws;
  int rows = 0;
  try {
    integrate(study, loop, x, ws, r, rows);
  } catch (const SimulationFailure& failure) {
    r.status = failure.status();
    r.message = failure.what();
  }
  truncate(r, rows);

  if (r.status == SimStatus::kOk) {
    for (int k = 0; k < r.t.size(); ++k) {
      const double fy_min = std::min(r.grf_rear(k, 1), r.grf_front(k, 1));
      if (!(fy_min > 0.0)) {
        std::ostringstream msg;
        msg << "normal force " << fy_min << " N <= 0 at the " << (r.grf_rear(k, 1) <= r.grf_front(k, 1) ? "rear" : "front")
            << " foot at t = " << r.t[k] << " s";
        r.status = SimStatus::kContactLost;
        r.message = msg.str();
        break;
      }
    }
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

SimulationResult simulate(const StudyConfig& study) {
  const SimulationSetup setup = make_setup(study, study.perturbation.mode, study.perturbation.errors);
  return simulate(study, setup, study.initial);
}

} // namespace bipedmc
