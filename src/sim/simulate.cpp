#include "sim/simulate.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <boost/numeric/odeint.hpp>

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

SimulationSetup make_setup(const Scenario& study, UncertaintyMode mode, const RelativeErrors& errors) {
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

/// Rows of the uniform output grid over [0, duration], both ends included.
int output_count(double duration, const IntegratorConfig& integrator) {
  return static_cast<int>(std::floor(duration / integrator.dt_output + 1e-9)) + 1;
}

void allocate(SimulationResult& r, int n) {
  r.t.resize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T})
    s->resize(n, kNumLinks);
  r.tau.resize(n, kNumActuators);
  for (Series* s : {&r.p, &r.p_dot, &r.p_ref, &r.p_dot_ref, &r.e, &r.s})
    s->resize(n, kNumCoords);
  for (Series* s : {&r.lambda, &r.grf_rear, &r.grf_front})
    s->resize(n, 2);
  r.mu_required.resize(n);
  r.mu_com_bound.resize(n);
  r.delta_D.resize(n, kNumLinks);
  for (Series* s : {&r.C_delta_D, &r.switching_gain, &r.K_diag, &r.K_coupling})
    s->resize(n, kNumCoords);
}

void truncate(SimulationResult& r, int n) {
  r.t.conservativeResize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T, &r.tau, &r.p, &r.p_dot, &r.p_ref,
                    &r.p_dot_ref, &r.e, &r.s, &r.lambda, &r.grf_rear, &r.grf_front, &r.delta_D, &r.C_delta_D,
                    &r.switching_gain, &r.K_diag, &r.K_coupling}) {
    s->conservativeResize(n, s->cols());
  }
  r.mu_required.conservativeResize(n);
  r.mu_com_bound.conservativeResize(n);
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
  r.mu_com_bound[k] = friction_ratio(rear + lambda);

  // Lyapunov diagnostics: T* = C^-(u - B p_dot) + H with the true model, K = C C_hat^-.
  // A null-space torque (C_hat T_null = 0) is part of the uncertainty the plant sees:
  // s_dot = C (T_eq + T_null - T*) - C C_hat^- k (src/control/README.md).
  const Mat35& C = ws.plant.C;
  const Mat35& C_hat = ws.controller.model_hat.C;
  const Vec5 T_star = pseudo_inverse_apply(C, s.control.u - ws.plant.B * s.p_dot) + ws.plant.h;
  const Vec5 delta_D = s.control.T_eq + s.control.T_null - T_star;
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

/// What every integration loop shares: the counted right-hand side, the checks of a step,
/// and the recording of output row k (k counts the rows recorded so far, also when a
/// SimulationFailure unwinds out of the loop).
struct Integration {
  const IntegratorConfig& cfg;
  const ClosedLoop& loop;
  LoopWorkspace& ws;
  SimulationResult& r;
  int& k;
  int n; ///< output rows
  long rhs_count = 0;

  void rhs(const State& x, State& dxdt, double t) {
    ++rhs_count;
    loop.rhs(x, dxdt, t, ws);
  }
  void accept_step(const State& x, double t, double dt) {
    ++r.steps;
    if (!finite(x)) fail("non-finite state", t);
    if (r.steps > cfg.max_steps)
      fail("step budget of " + std::to_string(cfg.max_steps) + " steps exhausted", t);
    if (!(dt > 1e-14)) fail("step size underflow (" + std::to_string(dt) + " s)", t);
  }
  void record_row(const State& x) {
    record(loop, x, time(k), k, ws, r);
    ++k;
  }
  double time(int row) const { return row * cfg.dt_output; }
  [[noreturn]] static void fail(const std::string& what, double t) {
    std::ostringstream msg;
    msg << what << " at t = " << t << " s";
    throw SimulationFailure(SimStatus::kIntegrationFailed, msg.str());
  }
};

/// Fixed step: dt_fixed rounded so that an integer number of steps spans dt_output.
void integrate_fixed(Integration& in, State x) {
  const long substeps = std::max(1L, std::lround(in.cfg.dt_output / in.cfg.dt_fixed));
  const double h = in.cfg.dt_output / static_cast<double>(substeps);
  odeint::runge_kutta4<State> rk4;
  auto system = [&in](const State& xs, State& dxdt, double t) { in.rhs(xs, dxdt, t); };
  in.record_row(x);
  while (in.k < in.n) {
    const double t0 = in.time(in.k - 1);
    for (long j = 0; j < substeps; ++j) {
      rk4.do_step(system, x, t0 + j * h, h);
      in.accept_step(x, t0 + (j + 1) * h, h);
    }
    in.record_row(x);
  }
}

/// Error-controlled stepper with dense output (Dormand-Prince 5(4), Rosenbrock 4): the
/// output grid is read off the interpolant, the step size is left to the error control.
template <class Dense, class System, class ToState, class FromState>
void integrate_dense(Integration& in, Dense stepper, System system, const State& x0, ToState to_state,
                     FromState from_state) {
  stepper.initialize(from_state(x0), 0.0, std::min(1e-4, in.cfg.dt_output));
  in.record_row(x0);
  auto xk = from_state(x0);
  while (in.k < in.n) {
    const double tk = in.time(in.k);
    while (stepper.current_time() < tk) {
      stepper.do_step(system);
      in.accept_step(to_state(stepper.current_state()), stepper.current_time(), stepper.current_time_step());
    }
    stepper.calc_state(tk, xk);
    in.record_row(to_state(xk));
  }
}

// GCC 12 reports -Wmaybe-uninitialized inside Boost.Odeint when a stepper holding
// std::array temporaries is copied into its controlled wrapper (a false positive: the
// temporaries are written before they are read).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

/// Error-controlled stepper without dense output (Cash-Karp 5(4), Fehlberg 7(8)): the step
/// is shortened to land on every output time.
template <class Controlled> void integrate_controlled(Integration& in, Controlled stepper, State x) {
  auto system = [&in](const State& xs, State& dxdt, double t) { in.rhs(xs, dxdt, t); };
  double t = 0.0, dt = std::min(1e-4, in.cfg.dt_output);
  in.record_row(x);
  while (in.k < in.n) {
    const double tk = in.time(in.k);
    while (t < tk) {
      const bool last = dt >= tk - t;
      double h = last ? tk - t : dt;
      const double h_tried = h;
      if (stepper.try_step(system, x, t, h) == odeint::success) {
        if (last) t = tk; // exactly on the grid
        in.accept_step(x, t, h_tried);
        if (!last) dt = h;
      } else {
        dt = h;
        if (!(dt > 1e-14)) Integration::fail("step size underflow", t);
      }
    }
    in.record_row(x);
  }
}

/// Boost 1.74's Rosenbrock 4 coefficients with the sign of d4 corrected: the method's d
/// coefficients (the gamma_i sums multiplying df/dt) are 0.25, -0.1043, 0.1035, -0.0362 in
/// Hairer & Wanner's ROS4 set, but odeint prints +0.0362.  The error only shows for a
/// time-dependent right-hand side -- ours is, through the reference -- where it degrades the
/// method to first order (results/work_precision.md).  The member hides the base's d4.
struct CorrectedRosenbrockCoefficients : odeint::default_rosenbrock_coefficients<double> {
  const double d4 = -0.3620000000000023e-01;
};

/// Rosenbrock 4 needs ublas state types and the Jacobian; the Jacobian (and df/dt) come
/// from central finite differences of the right-hand side.
void integrate_rosenbrock(Integration& in, const State& x0) {
  using Vector = boost::numeric::ublas::vector<double>;
  using Matrix = boost::numeric::ublas::matrix<double>;
  auto to_state = [](const Vector& v) {
    State x;
    for (int i = 0; i < kStateSize; ++i)
      x[static_cast<size_t>(i)] = v[static_cast<size_t>(i)];
    return x;
  };
  auto from_state = [](const State& x) {
    Vector v(kStateSize);
    for (int i = 0; i < kStateSize; ++i)
      v[static_cast<size_t>(i)] = x[static_cast<size_t>(i)];
    return v;
  };
  auto rhs = [&](const Vector& v, Vector& dxdt, double t) {
    State d;
    in.rhs(to_state(v), d, t);
    dxdt = from_state(d);
  };
  auto jacobian = [&](const Vector& v, Matrix& J, double t, Vector& dfdt) {
    const State x = to_state(v);
    State fp, fm;
    for (int j = 0; j < kStateSize; ++j) {
      State xp = x, xm = x;
      const double h = 1e-7 * std::max(1.0, std::abs(x[static_cast<size_t>(j)]));
      xp[static_cast<size_t>(j)] += h;
      xm[static_cast<size_t>(j)] -= h;
      in.rhs(xp, fp, t);
      in.rhs(xm, fm, t);
      for (int i = 0; i < kStateSize; ++i)
        J(static_cast<size_t>(i), static_cast<size_t>(j)) =
            (fp[static_cast<size_t>(i)] - fm[static_cast<size_t>(i)]) / (2.0 * h);
    }
    const double ht = 1e-7;
    in.rhs(x, fp, t + ht);
    in.rhs(x, fm, t - ht);
    for (int i = 0; i < kStateSize; ++i)
      dfdt[static_cast<size_t>(i)] = (fp[static_cast<size_t>(i)] - fm[static_cast<size_t>(i)]) / (2.0 * ht);
  };
  integrate_dense(in,
                  odeint::make_dense_output(in.cfg.abs_tol, in.cfg.rel_tol,
                                            odeint::rosenbrock4<double, CorrectedRosenbrockCoefficients>()),
                  std::make_pair(rhs, jacobian), x0, to_state, from_state);
}

/// Integrates from x at t = 0 with the study's stepper and records every output time.
/// Throws SimulationFailure on a numerical failure; `k` counts the rows recorded.
void integrate(const IntegratorConfig& cfg, int n, const ClosedLoop& loop, State x, LoopWorkspace& ws,
               SimulationResult& r, int& k) {
  k = 0;
  Integration in{cfg, loop, ws, r, k, n};
  struct CountGuard { // keep the counter even when a failure unwinds the stack
    const Integration& in;
    ~CountGuard() { in.r.rhs_evaluations = in.rhs_count; }
  } guard{in};
  const std::string& s = cfg.stepper;
  if (s == "rk4") {
    integrate_fixed(in, x);
  } else if (s == "dopri5") {
    auto system = [&in](const State& xs, State& dxdt, double t) { in.rhs(xs, dxdt, t); };
    const auto same = [](const State& v) { return v; };
    integrate_dense(in,
                    odeint::make_dense_output(cfg.abs_tol, cfg.rel_tol, odeint::runge_kutta_dopri5<State>()),
                    system, x, same, same);
  } else if (s == "cash_karp") {
    integrate_controlled(
        in, odeint::make_controlled(cfg.abs_tol, cfg.rel_tol, odeint::runge_kutta_cash_karp54<State>()), x);
  } else if (s == "fehlberg78") {
    integrate_controlled(
        in, odeint::make_controlled(cfg.abs_tol, cfg.rel_tol, odeint::runge_kutta_fehlberg78<State>()), x);
  } else if (s == "rosenbrock4") {
    integrate_rosenbrock(in, x);
  } else {
    throw std::invalid_argument("unknown stepper '" + s + "'");
  }
}

#pragma GCC diagnostic pop

} // namespace

SimulationResult simulate(const SimulationSetup& setup, const InitialStateConfig& initial,
                          const IntegratorConfig& integrator) {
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

  const int n = output_count(setup.reference.duration(), integrator);
  allocate(r, n);
  LoopWorkspace ws;
  int rows = 0;
  try {
    integrate(integrator, n, loop, x, ws, r, rows);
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
  const SimulationSetup setup = make_setup(scenario, scenario.perturbation.mode, scenario.perturbation.errors);
  return simulate(setup, scenario.initial, scenario.integrator);
}

} // namespace bipedmc
