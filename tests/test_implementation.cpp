// The controller as it runs on a robot (issue #14, src/sim/implementation.md): every effect off
// is the ideal loop bit for bit; the sampled-data driver is exact on a linear system (matrix
// exponential); zero-order hold converges to the continuous law, first order in the period;
// saturation is never exceeded and the passive ankle stays 0; the actuator's lag and rate
// limit are solved exactly; slip is found at its onset; bad settings are refused by key.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "metric_accuracy.hpp"
#include "sim/actuator.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/closed_loop.hpp"
#include "sim/implementation_metrics.hpp"
#include "sim/integrate_sampled.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {
namespace {

/// The committed study on the integrator these tests were written for, dopri5 at 1e-7 with the
/// reference right-hand side (the studies' own before issue #13; they now use the default).
StudyConfig study(const std::string& name) {
  return with_previous_integrator(load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml"));
}

void expect_same_series(const SimulationResult& a, const SimulationResult& b) {
  ASSERT_EQ(a.t.size(), b.t.size());
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.theta_dot, b.theta_dot);
  EXPECT_EQ(a.theta_ddot, b.theta_ddot);
  EXPECT_EQ(a.T, b.T);
  EXPECT_EQ(a.tau, b.tau);
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.e, b.e);
  EXPECT_EQ(a.s, b.s);
  EXPECT_EQ(a.grf_rear, b.grf_rear);
  EXPECT_EQ(a.grf_front, b.grf_front);
  EXPECT_EQ(a.mu_required, b.mu_required);
  EXPECT_EQ(a.delta_D, b.delta_D);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);
}

// ---------------------------------------------------------------------------------------
// Every effect off.

TEST(Implementation, OffIsTheIdealLoopBitForBit) {
  const StudyConfig st = study("paper");
  ASSERT_TRUE(st.implementation.ideal());
  const SimulationResult r = simulate(st);
  ASSERT_EQ(r.status, SimStatus::kOk) << r.message;

  // The loop as it was before the implementation effects: no ImplementationConfig at all.
  const SimulationSetup setup = make_setup(st, st.perturbation.mode, st.perturbation.errors);
  const SlidingModeController controller(setup.estimate, setup.controller);
  const ClosedLoop loop(setup.plant, controller, setup.reference);
  const ReferencePoint r0 = setup.reference.at(0.0);
  State x{};
  for (int i = 0; i < kNumCoords; ++i) {
    x[kStateP + i] = r0.p[i] + st.initial.p_error[i];
    x[kStatePdot + i] = r0.p_dot[i] + st.initial.p_dot_error[i];
  }
  SimulationResult bare;
  const ode::Grid grid{static_cast<int>(output_row_count(st.reference.duration, st.integrator)),
                       st.integrator.dt_output};
  LoopWorkspace ws;
  BipedRecorder recorder(loop, ws, bare, grid.n);
  ode::Stats stats;
  const ode::StepperSettings settings{ode::Stepper::kDopri5,  st.integrator.abs_tol,   st.integrator.rel_tol,
                                      st.integrator.dt_fixed, st.integrator.max_steps, nullptr};
  ode::integrate_on_grid([&](const State& xs, State& d, double t) { loop.rhs(xs, d, t, ws); }, x, settings,
                         grid, recorder, stats);
  bare.steps = stats.steps;
  bare.rhs_evaluations = stats.rhs_evaluations;
  expect_same_series(r, bare);

  // A ground friction the motion never needs: the slip check changes nothing.
  StudyConfig rough = st;
  rough.implementation.ground_mu = 10.0;
  const SimulationResult r_rough = simulate(rough);
  EXPECT_EQ(r_rough.status, SimStatus::kOk);
  expect_same_series(r, r_rough);
}

// ---------------------------------------------------------------------------------------
// The sampled-data driver on x' = A x + B u, u_j = -K x(t_j) held (delay d periods): the
// exact solution over [t, t + tau] is [x; u] <- expm([[A, B], [0, 0]] tau) [x; u].

using Lin = std::array<double, 3>;
constexpr int kN = 3;

struct LinearPlant {
  Eigen::Matrix3d A;
  Eigen::Vector3d B;
  Eigen::RowVector3d K;
};

LinearPlant linear_plant() {
  LinearPlant p;
  p.A << 0.0, 1.0, 0.0, -4.0, -0.3, 1.0, 0.5, 0.0, -2.0;
  p.B << 0.0, 1.0, 0.5;
  p.K << 3.0, 1.5, -0.7;
  return p;
}

/// Propagates [x; u] exactly over tau.
Eigen::Vector3d exact_step(const LinearPlant& p, const Eigen::Vector3d& x, double u, double tau) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  M.topLeftCorner<3, 3>() = p.A;
  M.topRightCorner<3, 1>() = p.B;
  const Eigen::Matrix4d E = (M * tau).exp();
  Eigen::Vector4d z;
  z << x, u;
  return (E * z).head<3>();
}

/// Output rows of the exact sampled-data solution: events sorted in time, same conventions
/// as the driver (before the first delayed command, the command of t = 0 acts).
std::vector<Eigen::Vector3d> exact_rows(const LinearPlant& p, const Eigen::Vector3d& x0, double h, double d,
                                        double dt, int n) {
  struct Event {
    double t;
    int kind; // 0 control, 1 apply, 2 output
    long index;
  };
  std::vector<Event> events;
  const double t_end = (n - 1) * dt;
  for (long j = 0; j * h <= t_end + 1e-12; ++j) {
    events.push_back({j * h, 0, j});
    events.push_back({(j + d) * h, 1, j});
  }
  for (int k = 0; k < n; ++k)
    events.push_back({k * dt, 2, k});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    if (std::abs(a.t - b.t) > 1e-12) return a.t < b.t;
    return a.kind < b.kind;
  });
  std::vector<double> commands;
  std::vector<Eigen::Vector3d> rows(static_cast<std::size_t>(n));
  Eigen::Vector3d x = x0;
  double t = 0.0, u = 0.0;
  for (const Event& ev : events) {
    if (ev.t > t_end + 1e-12) break;
    if (ev.t > t) {
      x = exact_step(p, x, u, ev.t - t);
      t = ev.t;
    }
    if (ev.kind == 0) {
      commands.push_back(-p.K.dot(x));
      if (ev.index == 0) u = commands[0];
    } else if (ev.kind == 1) {
      u = commands[static_cast<std::size_t>(ev.index)];
    } else {
      rows[static_cast<std::size_t>(ev.index)] = x;
    }
  }
  return rows;
}

void check_linear(double h, double d, double dt, int n, ode::Stepper stepper = ode::Stepper::kCashKarp) {
  const LinearPlant p = linear_plant();
  const Eigen::Vector3d x0(0.3, -0.2, 0.1);
  double u = 0.0;
  std::vector<double> commands;
  const auto f = [&](const Lin& x, Lin& dxdt, double) {
    const Eigen::Vector3d v = p.A * Eigen::Map<const Eigen::Vector3d>(x.data()) + p.B * u;
    for (int i = 0; i < kN; ++i)
      dxdt[static_cast<std::size_t>(i)] = v[i];
  };
  const auto on_control = [&](Lin& x, double, long j) {
    commands.push_back(-p.K.dot(Eigen::Map<const Eigen::Vector3d>(x.data())));
    if (j == 0) u = commands[0];
  };
  const auto on_apply = [&](double, long j) { u = commands[static_cast<std::size_t>(j)]; };
  std::vector<Eigen::Vector3d> rows;
  const auto observer = [&](const Lin& x, double, int) { rows.emplace_back(x[0], x[1], x[2]); };
  ode::StepperSettings settings;
  settings.stepper = stepper;
  settings.abs_tol = 1e-15;
  settings.rel_tol = 1e-15;
  ode::Stats stats;
  ode::integrate_sampled(f, Lin{x0[0], x0[1], x0[2]}, settings, ode::Grid{n, dt}, ode::SampledSchedule{h, d},
                         on_control, on_apply, observer, stats);
  const std::vector<Eigen::Vector3d> exact = exact_rows(p, x0, h, d, dt, n);
  ASSERT_EQ(rows.size(), exact.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k)
    worst = std::max(worst, (rows[k] - exact[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-12) << "h = " << h << ", delay = " << d << ", stepper " << static_cast<int>(stepper);
  EXPECT_GT(commands.size(), 10U);
}

TEST(Implementation, SampledDriverMatchesExactDiscretizationOfLinearSystem) {
  // Every pair of the driver (Cash-Karp 5(4), Dormand-Prince 5(4) with its first-same-as-last
  // stage recomputed at the events, Fehlberg 7(8)).
  for (ode::Stepper stepper : {ode::Stepper::kCashKarp, ode::Stepper::kDopri5, ode::Stepper::kFehlberg78}) {
    check_linear(0.05, 0.0, 0.05, 41, stepper);  // output on the control instants
    check_linear(0.05, 0.0, 0.03, 61, stepper);  // output between them
    check_linear(0.05, 0.5, 0.03, 61, stepper);  // half a period of delay
    check_linear(0.05, 2.0, 0.02, 101, stepper); // two periods
  }
}

TEST(Implementation, SampledDriverRefusesAnImplicitStepper) {
  ode::StepperSettings settings;
  settings.stepper = ode::Stepper::kRadau5;
  ode::Stats stats;
  const auto f = [](const Lin& x, Lin& dxdt, double) { dxdt = x; };
  const auto none = [](auto&&...) {};
  EXPECT_THROW(ode::integrate_sampled(f, Lin{}, settings, ode::Grid{3, 0.1}, ode::SampledSchedule{0.1, 0.0},
                                      none, none, none, stats),
               std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Zero-order hold converges to the continuous law, first order in the period.

TEST(Implementation, ZeroOrderHoldConvergesFirstOrderToContinuous) {
  StudyConfig st = study("paper");
  st.integrator.abs_tol = 1e-10;
  st.integrator.rel_tol = 1e-10;
  const SimulationResult cont = simulate(st);
  ASSERT_EQ(cont.status, SimStatus::kOk) << cont.message;
  std::vector<double> log_h, log_err;
  for (double rate : {4000.0, 8000.0, 16000.0, 32000.0}) {
    st.implementation.control_rate = rate;
    const SimulationResult r = simulate(st);
    ASSERT_EQ(r.status, SimStatus::kOk) << r.message;
    ASSERT_EQ(r.t.size(), cont.t.size());
    const double err = (r.p - cont.p).cwiseAbs().maxCoeff();
    log_h.push_back(std::log(1.0 / rate));
    log_err.push_back(std::log(err));
  }
  // Least-squares slope of log(err) against log(h).
  const double n = static_cast<double>(log_h.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < log_h.size(); ++i) {
    sx += log_h[i];
    sy += log_err[i];
    sxx += log_h[i] * log_h[i];
    sxy += log_h[i] * log_err[i];
  }
  const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_NEAR(order, 1.0, 0.1);              // measured 1.003 (1.18e-6 at 4 kHz, 1.47e-7 at 32 kHz)
  EXPECT_LT(std::exp(log_err.back()), 1e-6); // 32 kHz: close to the continuous motion [m, rad]
}

// ---------------------------------------------------------------------------------------
// Actuators.

TEST(Implementation, ActuatorSegmentIsTheExactSolution) {
  // tau_dot = clamp((c - tau) / T, -r, r) by RK4 with a tiny step against the closed form.
  ActuatorSegment seg;
  seg.start << 0.0, 10.0, -5.0, 3.0, 0.0, 40.0;
  seg.command << 0.0, -20.0, 5.0, 3.0, 0.1, -40.0;
  seg.t0 = 0.2;
  seg.lag = 2e-3;
  seg.rate = 5000.0;
  const auto f = [&](const Vec6& y) {
    Vec6 d;
    for (int i = 0; i < 6; ++i)
      d[i] = std::clamp((seg.command[i] - y[i]) / seg.lag, -seg.rate, seg.rate);
    return d;
  };
  Vec6 y = seg.start;
  const double dt = 1e-7;
  double worst = 0.0;
  for (int k = 1; k <= 200000; ++k) { // 20 ms
    const Vec6 k1 = f(y), k2 = f(y + 0.5 * dt * k1), k3 = f(y + 0.5 * dt * k2), k4 = f(y + dt * k3);
    y += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (k % 1000 == 0) worst = std::max(worst, (y - seg.output(seg.t0 + k * dt)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6); // N m, of torques up to 80 N m apart (the kink costs RK4 its order)
  EXPECT_EQ(seg.output(seg.t0 + 1.0), seg.command);
  // Only the lag, only the rate limit.
  seg.rate = 0.0;
  EXPECT_NEAR(seg.output(seg.t0 + 1e-3)[1], -20.0 + 30.0 * std::exp(-0.5), 1e-12);
  seg.rate = 5000.0;
  seg.lag = 0.0;
  EXPECT_NEAR(seg.output(seg.t0 + 1e-3)[1], 5.0, 1e-12);
  EXPECT_EQ(seg.output(seg.t0 + 1e-2)[1], -20.0);
}

TEST(Implementation, SaturationNeverExceededAndPassiveAnkleExactlyZero) {
  StudyConfig st = study("paper");
  const SimulationResult free = simulate(st);
  ASSERT_EQ(free.status, SimStatus::kOk);
  const Vec6 peak = free.tau.cwiseAbs().colwise().maxCoeff().transpose();
  Vec6 limit = 0.6 * peak;
  limit[0] = 0.0;
  st.implementation.torque_limit = limit;
  for (double rate : {0.0, 2000.0}) {
    st.implementation.control_rate = rate;
    st.implementation.actuator_lag = rate > 0 ? 1e-3 : 0.0;
    st.implementation.rate_limit = rate > 0 ? 2e4 : 0.0;
    const SimulationResult r = simulate(st);
    ASSERT_GT(r.t.size(), 10) << r.message;
    bool active = false;
    for (int k = 0; k < r.tau.rows(); ++k) {
      EXPECT_EQ(r.tau(k, 0), 0.0);
      for (int i = 1; i < kNumActuators; ++i) {
        EXPECT_LE(std::abs(r.tau(k, i)), limit[i]) << "row " << k << " actuator " << i;
        active = active || std::abs(r.tau(k, i)) >= limit[i] * (1 - 1e-9);
      }
    }
    EXPECT_TRUE(active) << "the limits at 60 % of the peaks must bind";
  }
}

// ---------------------------------------------------------------------------------------
// Sampled sign switching: chattering at the control rate, at the cost of the control rate.

TEST(Implementation, SignSwitchingRunsUnderSampling) {
  StudyConfig st = study("paper");
  st.implementation.control_rate = 5000.0;
  const SimulationResult smooth = simulate(st);
  st.controller.switching = Switching::kSign;
  // With the paper's gains sign chatters hard enough at 5 kHz to lift the rear foot
  // (contact_lost): the run ends there, and goes on to the end with the contact held.
  const SimulationResult ended = simulate(st);
  const SimulationResult r = simulate(st, {}, AfterFailure::kHoldContact);
  EXPECT_TRUE(r.status == SimStatus::kOk || r.status == SimStatus::kContactLost) << r.message;
  EXPECT_EQ(r.t.size(), 101);
  EXPECT_EQ(ended.status, r.status);
  EXPECT_EQ(ended.t.size(), r.failure_row >= 0 ? r.failure_row + 1 : 101);
  // 500 control periods: a handful of smooth steps each, never the 10^6 of a stepper
  // chasing the discontinuity.
  EXPECT_LT(r.steps, 20 * 500);
  // It chatters: far more torque variation than tanh at the same rate.
  const double tv_sign = (r.tau.bottomRows(100) - r.tau.topRows(100)).cwiseAbs().sum();
  const double tv_tanh = (smooth.tau.bottomRows(100) - smooth.tau.topRows(100)).cwiseAbs().sum();
  EXPECT_GT(tv_sign, 3.0 * tv_tanh);
}

// ---------------------------------------------------------------------------------------
// Slip at a known onset: the first row where max over the feet of |F_x| / F_y exceeds mu.

TEST(Implementation, SlipDetectedAtItsOnset) {
  StudyConfig st = study("paper");
  const SimulationResult ref = simulate(st);
  ASSERT_EQ(ref.status, SimStatus::kOk);
  // Halfway between the ratio at t = 0 and the peak (0.233 and 0.328 for the paper's case).
  const double mu = 0.5 * (ref.mu_required[0] + ref.mu_required.maxCoeff());
  int onset = -1;
  for (int k = 0; k < ref.t.size() && onset < 0; ++k)
    if (ref.mu_required[k] > mu) onset = k;
  ASSERT_GT(onset, 0);
  st.implementation.ground_mu = mu;
  const SimulationResult r = simulate(st);
  EXPECT_EQ(r.status, SimStatus::kSlip);
  EXPECT_STREQ(to_string(r.status), "slip");
  EXPECT_EQ(r.slip_time, ref.t[onset]);
  EXPECT_EQ(r.slip_ratio, ref.mu_required[onset]);
  const double rear = std::abs(ref.grf_rear(onset, 0)) / ref.grf_rear(onset, 1);
  EXPECT_EQ(r.slip_foot, rear > mu ? 0 : 1);
  EXPECT_EQ(r.t.size(), onset + 1); // the sample ends there
  EXPECT_NE(r.message.find("slip at the"), std::string::npos) << r.message;
}

// ---------------------------------------------------------------------------------------
// Plant-only joint friction and the implementation metrics.

TEST(Implementation, JointFrictionDissipatesAndBalancesPower) {
  ImplementationConfig c;
  c.joint_viscous << 0.1, 0.5, 0.4, 0.3, 0.2, 0.6;
  c.joint_coulomb << 0.05, 1.0, 2.0, 0.0, 0.5, 0.3;
  c.coulomb_width = 0.02;
  const Vec5 w = (Vec5() << 0.7, -1.3, 0.2, 2.1, -0.4).finished();
  const Vec5 T = joint_friction_torque(c, w);
  // q_dot = A theta_dot; the power of T_f = A^T tau_f at theta_dot is tau_f . q_dot < 0.
  const Vec6 q_dot = (Vec6() << -w[0], w[0] - w[1], w[1] - w[2], w[3] - w[2], w[4] - w[3], -w[4]).finished();
  Vec6 tau;
  for (int i = 0; i < 6; ++i)
    tau[i] = -c.joint_viscous[i] * q_dot[i] - c.joint_coulomb[i] * std::tanh(q_dot[i] / c.coulomb_width);
  EXPECT_NEAR(T.dot(w), tau.dot(q_dot), 1e-12);
  EXPECT_LT(T.dot(w), 0.0);
  EXPECT_EQ(joint_friction_torque(c, Vec5::Zero()), Vec5::Zero());

  // On the paper's case: the controller, which does not model it, still tracks.
  StudyConfig st = study("paper");
  const SimulationResult ideal = simulate(st);
  st.implementation.joint_viscous = Vec6::Constant(0.5);
  st.implementation.joint_coulomb = Vec6::Constant(1.0);
  const SimulationResult r = simulate(st);
  ASSERT_EQ(r.status, SimStatus::kOk) << r.message;
  EXPECT_NE(r.e, ideal.e);
  EXPECT_LT(r.e.cwiseAbs().maxCoeff(), 2.0 * ideal.e.cwiseAbs().maxCoeff() + 1e-4);
}

TEST(Implementation, TorqueMetricsKnownAnswers) {
  SimulationResult r;
  r.tau.resize(4, kNumActuators);
  r.tau.setZero();
  r.tau.col(1) << 0.0, 2.0, -1.0, -1.0; // variation 2 + 3 + 0
  r.tau.col(5) << 5.0, 5.0, 4.0, 5.0;   // 0 + 1 + 1
  const Vec6 tv = torque_total_variation(r);
  EXPECT_EQ(tv[1], 5.0);
  EXPECT_EQ(tv[5], 2.0);
  EXPECT_EQ(tv[0], 0.0);
  Vec6 limit = Vec6::Zero();
  EXPECT_EQ(torque_limit_active_fraction(r, limit), 0.0);
  limit[5] = 5.0; // at the limit in rows 0, 1, 3
  EXPECT_EQ(torque_limit_active_fraction(r, limit), 0.75);
  limit[1] = 2.0; // row 1 again: still 3 of 4
  EXPECT_EQ(torque_limit_active_fraction(r, limit), 0.75);
}

TEST(Implementation, ChatterFrequencyKnownAnswers) {
  // A sine of f = 7 Hz on a fine grid: 2 reversals per period -> 7 Hz (within one reversal).
  const int n = 10001;
  const double T = 1.0;
  Eigen::VectorXd t(n), x(n);
  for (int k = 0; k < n; ++k) {
    t[k] = T * k / (n - 1);
    x[k] = 3.0 * std::sin(2.0 * M_PI * 7.0 * t[k] + 0.3);
  }
  EXPECT_NEAR(chatter_frequency(t, x), 7.0, 0.5 / T);
  // Chattering at every instant of a 1 kHz grid: period 2 h -> f_c / 2 = 500 Hz (999 reversals
  // over 1000 increments of 0.999 s).
  const int m = 1000;
  Eigen::VectorXd tc(m), xc(m);
  for (int k = 0; k < m; ++k) {
    tc[k] = 1e-3 * k;
    xc[k] = 10.0 + (k % 2 == 0 ? 1.0 : -1.0);
  }
  EXPECT_DOUBLE_EQ(chatter_frequency(tc, xc), 998.0 / (2.0 * 0.999));
  // Constant, monotone and rounding-level wiggles: no reversal.
  EXPECT_EQ(chatter_frequency(tc, Eigen::VectorXd::Constant(m, 4.0)), 0.0);
  Eigen::VectorXd ramp = tc;
  for (int k = 0; k < m; ++k)
    ramp[k] += (k % 2 ? 1e-15 : 0.0);
  EXPECT_EQ(chatter_frequency(tc, 100.0 * ramp), 0.0);
  // Held steps (zero increments between changes) do not reverse.
  Eigen::VectorXd held(6);
  held << 0, 0, 1, 1, 0, 0;
  EXPECT_DOUBLE_EQ(chatter_frequency(tc.head(6), held), 1.0 / (2.0 * 0.005));
}

TEST(Implementation, LimitActiveMetricPerActuatorInCampaignRows) {
  // Limits at 60 % of the ideal loop's peaks of three actuators: the metric row of compute_metrics
  // is the per-actuator fraction of output rows at the limit, never above it, 0 where unlimited.
  StudyConfig st = study("paper");
  const SimulationResult ideal = simulate(st);
  ASSERT_EQ(ideal.status, SimStatus::kOk) << ideal.message;
  SampleMetrics ideal_m;
  compute_metrics(ideal, ideal_m);
  for (int j = 0; j < kNumActuators; ++j) {
    EXPECT_EQ(ideal_m.at(kTorqueLimitActive, j), 0.0);
    EXPECT_GE(ideal_m.at(kChatterFrequency, j), 0.0);
  }
  for (int j : {2, 3, 5})
    st.implementation.torque_limit[j] = 0.6 * ideal.tau.col(j).cwiseAbs().maxCoeff();
  const SimulationResult r = simulate(st);
  SampleMetrics m;
  compute_metrics(r, m);
  ASSERT_TRUE(r.status == SimStatus::kOk || r.status == SimStatus::kContactLost) << r.message;
  EXPECT_EQ(r.torque_limit, st.implementation.torque_limit);
  for (int j = 0; j < kNumActuators; ++j) {
    long at = 0;
    for (int k = 0; k < r.tau.rows(); ++k)
      at += std::abs(r.tau(k, j)) >= (1.0 - 1e-12) * r.torque_limit[j] && r.torque_limit[j] > 0.0;
    EXPECT_EQ(m.at(kTorqueLimitActive, j), static_cast<double>(at) / static_cast<double>(r.tau.rows()));
    if (r.torque_limit[j] > 0.0) {
      EXPECT_GT(m.at(kTorqueLimitActive, j), 0.0) << "actuator " << j;
      EXPECT_LE(m.at(kPeakTau, j), r.torque_limit[j]);
    } else {
      EXPECT_EQ(m.at(kTorqueLimitActive, j), 0.0);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Refusals, with the key named.

std::string refused_key(const std::string& implementation, const std::string& extra = "") {
  std::string text = "[reference]\nduration = 0.1\n" + extra + "[implementation]\n" + implementation + "\n";
  try {
    parse_study(text, "bad.toml");
  } catch (const StudyError& e) {
    return e.key();
  }
  return "";
}

TEST(Implementation, BadInputRefusedWithTheKeyNamed) {
  EXPECT_EQ(refused_key("control_rate = 5"), "implementation.control_rate"); // period 0.2 s > 0.1 s
  EXPECT_EQ(refused_key("control_rate = -1"), "implementation.control_rate");
  EXPECT_EQ(refused_key("control_rate = 1000\ndelay = 10.5"), "implementation.delay");
  EXPECT_EQ(refused_key("delay = 1"), "implementation.delay"); // no sampling
  EXPECT_EQ(refused_key("actuator_lag = 1e-3"), "implementation.actuator_lag");
  EXPECT_EQ(refused_key("rate_limit = 100"), "implementation.rate_limit");
  EXPECT_EQ(refused_key("torque_limit = [0, 10, 10, -1, 10, 10]"), "implementation.torque_limit");
  EXPECT_EQ(refused_key("ground_mu = -0.1"), "implementation.ground_mu");
  EXPECT_EQ(refused_key("joint_viscous = -1"), "implementation.joint_viscous");
  EXPECT_EQ(refused_key("control_rate = 1000\ndelay = 10"), "");
  EXPECT_EQ(refused_key("control_rate = 10"), ""); // period 0.1 s = the phase
  // sign: refused with dopri5 in continuous time, accepted under sampling.
  EXPECT_EQ(refused_key("", "[controller]\nswitching = \"sign\"\n"), "controller.switching");
  EXPECT_EQ(refused_key("control_rate = 1000", "[controller]\nswitching = \"sign\"\n"), "");
}

} // namespace
} // namespace bipedmc
