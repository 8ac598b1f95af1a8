// The generic integration driver (src/sim/integrate_on_grid.hpp): every stepper on ODEs with
// known solutions, its observed convergence order, the output grid and the step checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "sim/integrate_on_grid.hpp"

namespace bipedmc::ode {

const char* name(Stepper s) {
  switch (s) {
  case Stepper::kDopri5: return "dopri5";
  case Stepper::kCashKarp: return "cash_karp";
  case Stepper::kFehlberg78: return "fehlberg78";
  case Stepper::kRosenbrock4: return "rosenbrock4";
  case Stepper::kRk4: return "rk4";
  case Stepper::kRadau5: return "radau5";
  }
  return "unknown";
}

// Test names and messages print the stepper by name (found by GoogleTest through ADL).
void PrintTo(Stepper s, std::ostream* os) {
  *os << name(s);
}

namespace {

namespace odeint = boost::numeric::odeint;

using State1 = std::array<double, 1>;
using State2 = std::array<double, 2>;

// Non-autonomous test problem: y' = -y + cos t, y(0) = 1, solved by
//   y(t) = (sin t + cos t) / 2 + e^{-t} / 2.
// Its df/dt = -sin t is what exposes a wrong Rosenbrock d_i.
void forced_decay(const State1& x, State1& dxdt, double t) {
  dxdt[0] = -x[0] + std::cos(t);
}
double forced_decay_exact(double t) {
  return 0.5 * (std::sin(t) + std::cos(t)) + 0.5 * std::exp(-t);
}

// Mildly stiff linear problem (eigenvalues -1 and -50): x1' = -x1 + x2, x2' = -50 x2,
// x(0) = (1, 1), solved by x2 = e^{-50t}, x1 = (1 + 1/49) e^{-t} - e^{-50t} / 49.
void stiff_linear(const State2& x, State2& dxdt, double) {
  dxdt[0] = -x[0] + x[1];
  dxdt[1] = -50.0 * x[1];
}
State2 stiff_linear_exact(double t) {
  return {(1.0 + 1.0 / 49.0) * std::exp(-t) - std::exp(-50.0 * t) / 49.0, std::exp(-50.0 * t)};
}

/// Nominal order of the solution each error-controlled stepper advances.
double nominal_order(Stepper s) {
  switch (s) {
  case Stepper::kDopri5: return 5.0;
  case Stepper::kCashKarp: return 5.0;
  case Stepper::kFehlberg78: return 8.0;
  case Stepper::kRosenbrock4: return 4.0;
  case Stepper::kRk4: return 4.0;
  case Stepper::kRadau5: return 5.0;
  }
  return 0.0;
}

struct Outcome {
  double max_error = 0.0; ///< max over the grid of the max-norm error
  Stats stats;
};

/// Runs the driver (or `integrate` given as a callable with the driver's signature) on the
/// forced decay and records the error at every output time.
template <class Integrate>
Outcome run_forced_decay(Integrate integrate, const StepperSettings& settings, const Grid& grid) {
  Outcome out;
  integrate(
      forced_decay, State1{1.0}, settings, grid,
      [&](const State1& x, double t, int) {
        out.max_error = std::max(out.max_error, std::abs(x[0] - forced_decay_exact(t)));
      },
      out.stats);
  return out;
}

Outcome run_stiff_linear(const StepperSettings& settings, const Grid& grid) {
  Outcome out;
  integrate_on_grid(
      stiff_linear, State2{1.0, 1.0}, settings, grid,
      [&](const State2& x, double t, int) {
        const State2 exact = stiff_linear_exact(t);
        out.max_error = std::max({out.max_error, std::abs(x[0] - exact[0]), std::abs(x[1] - exact[1])});
      },
      out.stats);
  return out;
}

const auto driver = [](auto&&... args) { integrate_on_grid(args...); };
const auto boost_rosenbrock = [](auto&&... args) {
  integrate_rosenbrock4<odeint::default_rosenbrock_coefficients<double>>(args...);
};

StepperSettings settings_for(Stepper s, double tol) {
  StepperSettings settings;
  settings.stepper = s;
  settings.abs_tol = settings.rel_tol = tol;
  settings.dt_fixed = 1e-3;
  settings.max_steps = 10000000;
  return settings;
}

/// Observed order of an adaptive stepper: err ~ N^-p over the accepted steps N, from two
/// tolerances far apart (1e-6 and 1e-10), on a grid too coarse to limit the step.
double observed_order(const Outcome& coarse, const Outcome& fine) {
  return std::log(coarse.max_error / fine.max_error) /
         std::log(static_cast<double>(fine.stats.steps) / static_cast<double>(coarse.stats.steps));
}

class SteppersTest : public ::testing::TestWithParam<Stepper> {};

INSTANTIATE_TEST_SUITE_P(AllSteppers, SteppersTest,
                         ::testing::Values(Stepper::kDopri5, Stepper::kCashKarp, Stepper::kFehlberg78,
                                           Stepper::kRosenbrock4, Stepper::kRk4),
                         [](const ::testing::TestParamInfo<Stepper>& info) { return name(info.param); });

TEST_P(SteppersTest, ObserverSeesEveryGridTimeOnceInOrder) {
  const Grid grid{21, 0.1};
  std::vector<int> rows;
  std::vector<double> times;
  Stats stats;
  double max_error = 0.0;
  integrate_on_grid(
      forced_decay, State1{1.0}, settings_for(GetParam(), 1e-9), grid,
      [&](const State1& x, double t, int row) {
        rows.push_back(row);
        times.push_back(t);
        max_error = std::max(max_error, std::abs(x[0] - forced_decay_exact(t)));
      },
      stats);
  ASSERT_EQ(rows.size(), static_cast<size_t>(grid.n));
  for (int k = 0; k < grid.n; ++k) {
    EXPECT_EQ(rows[static_cast<size_t>(k)], k);
    EXPECT_EQ(times[static_cast<size_t>(k)], k * grid.dt) << "row " << k; // bit for bit
  }
  EXPECT_LT(max_error, 1e-8);
  EXPECT_GT(stats.steps, 0);
  EXPECT_GT(stats.rhs_evaluations, stats.steps);
}

TEST_P(SteppersTest, ConvergesAtItsOrderOnNonAutonomousProblem) {
  const Stepper s = GetParam();
  if (s == Stepper::kRk4) {
    // Fixed step: halving h divides the error by 2^4.
    const Grid grid{11, 0.2};
    std::vector<double> errors;
    for (double h : {0.02, 0.01, 0.005}) {
      StepperSettings st = settings_for(s, 0.0);
      st.dt_fixed = h;
      errors.push_back(run_forced_decay(driver, st, grid).max_error);
    }
    for (size_t i = 0; i + 1 < errors.size(); ++i)
      EXPECT_NEAR(std::log2(errors[i] / errors[i + 1]), 4.0, 0.2) << errors[i] << " / " << errors[i + 1];
    return;
  }
  // Error-controlled: the error follows the tolerance, and falls with the steps taken like
  // N^-p with p no less than the nominal order minus one half.
  const Grid grid{3, 5.0};
  const Outcome coarse = run_forced_decay(driver, settings_for(s, 1e-6), grid);
  const Outcome fine = run_forced_decay(driver, settings_for(s, 1e-10), grid);
  EXPECT_LT(coarse.max_error, 10 * 1e-6);
  EXPECT_LT(fine.max_error, 10 * 1e-10);
  EXPECT_GT(observed_order(coarse, fine), nominal_order(s) - 0.5)
      << coarse.max_error << " in " << coarse.stats.steps << " steps, " << fine.max_error << " in "
      << fine.stats.steps;
}

TEST_P(SteppersTest, ErrorFollowsToleranceOnStiffLinearSystem) {
  const Stepper s = GetParam();
  const Grid grid{11, 0.2};
  if (s == Stepper::kRk4) {
    // h |lambda| = 0.25 .. 0.06, inside rk4's stability interval (2.785) and asymptotic.
    std::vector<double> errors;
    for (double h : {0.005, 0.0025, 0.00125}) {
      StepperSettings st = settings_for(s, 0.0);
      st.dt_fixed = h;
      errors.push_back(run_stiff_linear(st, grid).max_error);
    }
    for (size_t i = 0; i + 1 < errors.size(); ++i)
      EXPECT_NEAR(std::log2(errors[i] / errors[i + 1]), 4.0, 0.3) << errors[i] << " / " << errors[i + 1];
    return;
  }
  // The explicit steppers' steps are set by stability here, so only the error's scaling
  // with the tolerance is a property of the method: at most 10 tol, and a hundred times
  // smaller tolerance gives at least ten times smaller error.
  double previous = 0.0;
  for (double tol : {1e-5, 1e-7, 1e-9}) {
    const double error = run_stiff_linear(settings_for(s, tol), grid).max_error;
    EXPECT_LT(error, 10 * tol) << "tol " << tol;
    if (previous > 0.0) {
      EXPECT_LT(error, previous / 10) << "tol " << tol;
    }
    previous = error;
  }
}

TEST_P(SteppersTest, StepBudgetExhausted) {
  StepperSettings settings = settings_for(GetParam(), 1e-8);
  settings.max_steps = 5;
  Stats stats;
  int calls = 0;
  try {
    integrate_on_grid(
        forced_decay, State1{1.0}, settings, Grid{11, 0.2}, [&](const State1&, double, int) { ++calls; },
        stats);
    FAIL() << "no failure";
  } catch (const IntegrationFailure& failure) {
    EXPECT_EQ(std::string(failure.what()).rfind("step budget of 5 steps exhausted at t = ", 0), 0u)
        << failure.what();
  }
  EXPECT_EQ(stats.steps, 6); // the step that broke the budget counts
  EXPECT_EQ(calls, 1);       // t = 0 only: five steps never reach t = 0.2
}

TEST_P(SteppersTest, NonFiniteStateDetected) {
  // The right-hand side turns to NaN for t > 0.5; rows 0.0 .. 0.4 are observed.
  const auto nan_after = [](const State1& x, State1& dxdt, double t) {
    dxdt[0] = t > 0.5 ? std::nan("") : -x[0];
  };
  Stats stats;
  int calls = 0;
  const auto count = [&](const State1&, double, int) { ++calls; };
  if (GetParam() == Stepper::kRosenbrock4) {
    // Rosenbrock's error control rejects every NaN step (its error norm is NaN, never < 1)
    // until Odeint gives up (step_adjustment_error): reported as an IntegrationFailure like
    // every other failure, so that simulate() records it instead of letting it escape.
    try {
      integrate_on_grid(nan_after, State1{1.0}, settings_for(GetParam(), 1e-8), Grid{11, 0.2}, count, stats);
      FAIL() << "no failure";
    } catch (const IntegrationFailure& failure) {
      EXPECT_EQ(std::string(failure.what()).rfind("the stepper gave up: ", 0), 0u) << failure.what();
    }
    EXPECT_EQ(calls, 3);
    return;
  }
  try {
    integrate_on_grid(nan_after, State1{1.0}, settings_for(GetParam(), 1e-8), Grid{11, 0.2}, count, stats);
    FAIL() << "no failure";
  } catch (const IntegrationFailure& failure) {
    EXPECT_EQ(std::string(failure.what()).rfind("non-finite state at t = ", 0), 0u) << failure.what();
  }
  EXPECT_EQ(calls, 3);
}

TEST_P(SteppersTest, SingularityEndsTheRunAtItsTime) {
  // y' = 1 / (1 - t): y = -ln(1 - t) has no solution past t = 1.  The adaptive steppers
  // shrink the step until it underflows; a stage landing on t = 1 gives an infinite state.
  const auto singular = [](const State1&, State1& dxdt, double t) { dxdt[0] = 1.0 / (1.0 - t); };
  Stats stats;
  int calls = 0;
  try {
    integrate_on_grid(
        singular, State1{0.0}, settings_for(GetParam(), 1e-8), Grid{11, 0.2},
        [&](const State1&, double, int) { ++calls; }, stats);
    FAIL() << "no failure";
  } catch (const IntegrationFailure& failure) {
    const std::string what = failure.what();
    EXPECT_TRUE(what.rfind("step size underflow", 0) == 0 || what.rfind("non-finite state", 0) == 0) << what;
    EXPECT_NE(what.find("at t = 1 s"), std::string::npos) << what;
  }
  EXPECT_EQ(calls, 5); // t = 0 .. 0.8
}

// Boost 1.74's Rosenbrock 4 coefficients (d4 = +0.0362) lose the method's order on a
// non-autonomous problem; with d4 = -0.0362 it is fourth order.  The same order assertion
// as above, on both.
TEST(SteppersRosenbrock4Coefficients, BoostsOwnCoefficientsFailTheOrderTest) {
  const Grid grid{3, 5.0};
  const StepperSettings coarse_settings = settings_for(Stepper::kRosenbrock4, 1e-6);
  const StepperSettings fine_settings = settings_for(Stepper::kRosenbrock4, 1e-10);
  const double corrected = observed_order(run_forced_decay(driver, coarse_settings, grid),
                                          run_forced_decay(driver, fine_settings, grid));
  const double boost = observed_order(run_forced_decay(boost_rosenbrock, coarse_settings, grid),
                                      run_forced_decay(boost_rosenbrock, fine_settings, grid));
  EXPECT_GT(corrected, 3.5);
  EXPECT_LT(boost, 1.5); // first order, as results/work_precision.md found on the biped
}

/// Global error at t = 2 of `steps` fixed Rosenbrock steps on the forced decay, with the
/// driver's finite-difference Jacobian.
template <class Coefficients> double fixed_step_rosenbrock_error(int steps) {
  const auto f = [](const State1& x, State1& dxdt, double t) { forced_decay(x, dxdt, t); };
  const RosenbrockSystem<State1, decltype(f)> system{f};
  odeint::rosenbrock4<double, Coefficients> stepper;
  boost::numeric::ublas::vector<double> x(1);
  x[0] = 1.0;
  const double T = 2.0, h = T / steps;
  for (int j = 0; j < steps; ++j)
    stepper.do_step(system.odeint_pair(), x, j * h, h);
  return std::abs(x[0] - forced_decay_exact(T));
}

TEST(SteppersRosenbrock4Coefficients, FixedStepOrder) {
  // Halving a fixed step: the corrected method's error falls by 2^4, Boost's by 2^1.
  const double c1 = fixed_step_rosenbrock_error<CorrectedRosenbrockCoefficients>(20);
  const double c2 = fixed_step_rosenbrock_error<CorrectedRosenbrockCoefficients>(40);
  const double b1 = fixed_step_rosenbrock_error<odeint::default_rosenbrock_coefficients<double>>(20);
  const double b2 = fixed_step_rosenbrock_error<odeint::default_rosenbrock_coefficients<double>>(40);
  EXPECT_NEAR(std::log2(c1 / c2), 4.0, 0.3) << c1 << " / " << c2;
  EXPECT_LT(std::log2(b1 / b2), 2.0) << b1 << " / " << b2;
}

} // namespace
} // namespace bipedmc::ode
