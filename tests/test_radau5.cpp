// Radau IIA-5 (src/sim/radau5.hpp): its constants against the Butcher tableau, its order on a
// problem with a known solution, Hairer & Wanner's stiff test problems against the published
// reference values of the Test Set for IVP Solvers (Mazzia & Magherini, Univ. Bari: problems
// VDPOL and ROBER, computed there with RADAU in extended precision), the named failures, and
// the paper case against dopri5 at 1e-12 on every metric.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Dense>

#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/simulate.hpp"

namespace bipedmc::ode {
namespace {

using State1 = std::array<double, 1>;
using State2 = std::array<double, 2>;
using State3 = std::array<double, 3>;

StepperSettings radau(double atol, double rtol) {
  StepperSettings s;
  s.stepper = Stepper::kRadau5;
  s.abs_tol = atol;
  s.rel_tol = rtol;
  s.max_steps = 10000000;
  return s;
}

TEST(Radau5, TransformationDiagonalisesTheInverseButcherMatrix) {
  const double s6 = std::sqrt(6.0);
  Eigen::Matrix3d A;
  A << (88 - 7 * s6) / 360, (296 - 169 * s6) / 1800, (-2 + 3 * s6) / 225, (296 + 169 * s6) / 1800,
      (88 + 7 * s6) / 360, (-2 - 3 * s6) / 225, (16 - s6) / 36, (16 + s6) / 36, 1.0 / 9;
  Eigen::Matrix3d T, Ti;
  using namespace radau5;
  T << kT11, kT12, kT13, kT21, kT22, kT23, kT31, 1.0, 0.0;
  Ti << kTi11, kTi12, kTi13, kTi21, kTi22, kTi23, kTi31, kTi32, kTi33;
  EXPECT_LT((T * Ti - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  Eigen::Matrix3d L;
  L << kU1, 0, 0, 0, kAlph, -kBeta, 0, kBeta, kAlph;
  EXPECT_LT((Ti * A.inverse() * T - L).cwiseAbs().maxCoeff(), 1e-13);
  // Nodes are the row sums of A, c3 = 1 (stiffly accurate: the last row of A is b).
  EXPECT_NEAR(A.row(0).sum(), kC1, 1e-15);
  EXPECT_NEAR(A.row(1).sum(), kC2, 1e-15);
  EXPECT_NEAR(A.row(2).sum(), 1.0, 1e-15);
}

// The stage systems through the Schur complement of the tracking structure
// (src/sim/radau5_stage_solver.hpp) against Eigen's LU of the whole matrices: random velocity
// rows (A, B, C) of the closed loop's magnitudes (B ~ the boundary layer's -4e3 1/s, A ~ 2Λ B,
// C ~ Λ² B), c = γ/h and (α + iβ)/h for steps from 1 µs to 4 ms.
TEST(Radau5StageSolver, TrackingSchurComplementSolvesTheWholeSystem) {
  constexpr int M = 3, N = 9;
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;
  using CVec = Eigen::Matrix<std::complex<double>, N, 1>;
  std::srand(20261223);
  for (int trial = 0; trial < 20; ++trial) {
    Mat J = Mat::Zero();
    J.block<M, M>(0, M).setIdentity();     // q' = v
    J.block<M, M>(2 * M, 0).setIdentity(); // w' = q - r(t)
    J.block<M, M>(M, 0) = 2.4e5 * Eigen::Matrix3d::Random();
    J.block<M, M>(M, M) = 4e3 * Eigen::Matrix3d::Random();
    J.block<M, M>(M, 2 * M) = 3.6e6 * Eigen::Matrix3d::Random();
    for (double h : {1e-6, 1e-4, 4e-3}) {
      const double c1 = radau5::kU1 / h;
      const std::complex<double> c2(radau5::kAlph / h, radau5::kBeta / h);
      radau5::GeneralStageSolver<N> general;
      radau5::TrackingStageSolver<N, M> tracking;
      general.factorize(J, c1, c2);
      tracking.factorize(J, c1, c2);
      const Vec b = Vec::Random();
      const CVec bc = CVec::Random();
      const Vec x = tracking.solve_real(b), xg = general.solve_real(b);
      const CVec xc = tracking.solve_complex(bc), xcg = general.solve_complex(bc);
      // Backward error at rounding level (a solve of E x = b), and the general LU's answer.
      const Mat e1 = c1 * Mat::Identity() - J;
      Eigen::Matrix<std::complex<double>, N, N> e2 = -J.cast<std::complex<double>>();
      e2.diagonal().array() += c2;
      EXPECT_LT((e1 * x - b).norm() / (e1.norm() * x.norm() + b.norm()), 1e-15) << "h = " << h;
      EXPECT_LT((e2 * xc - bc).norm() / (e2.norm() * xc.norm() + bc.norm()), 1e-15) << "h = " << h;
      EXPECT_LT((x - xg).norm() / xg.norm(), 1e-11) << "h = " << h;
      EXPECT_LT((xc - xcg).norm() / xcg.norm(), 1e-11) << "h = " << h;
    }
  }
}

struct Untracked {
  void operator()(const State3&, State3&, double) const {}
};
struct Tracked {
  static constexpr int kTrackingBlock = 1;
  void operator()(const State3&, State3&, double) const {}
};
// A system declares the structure; the driver's counting wrapper passes it on.
static_assert(radau5::TrackingBlock<Untracked>::value == 0);
static_assert(radau5::TrackingBlock<Tracked>::value == 1);
static_assert(radau5::TrackingBlock<detail::CountedSystem<State3, Tracked>>::value == 1);
static_assert(radau5::TrackingBlock<detail::CountedSystem<State3, Untracked>>::value == 0);
static_assert(std::is_same_v<radau5::StageSolverFor<3, Tracked>::type, radau5::TrackingStageSolver<3, 1>>);
static_assert(std::is_same_v<radau5::StageSolverFor<3, Untracked>::type, radau5::GeneralStageSolver<3>>);

// y' = -y + cos t, y(0) = 1: y = (sin t + cos t) / 2 + e^{-t} / 2.
void forced_decay(const State1& x, State1& d, double t) {
  d[0] = -x[0] + std::cos(t);
}
double forced_decay_exact(double t) {
  return 0.5 * (std::sin(t) + std::cos(t)) + 0.5 * std::exp(-t);
}

struct Outcome {
  double max_error = 0.0;
  Stats stats;
  Radau5Counters counters;
};

Outcome run_forced_decay(double tol, const Grid& grid) {
  Outcome out;
  integrate_radau5(
      forced_decay, State1{1.0}, radau(tol, tol), grid,
      [&](const State1& x, double t, int) {
        out.max_error = std::max(out.max_error, std::abs(x[0] - forced_decay_exact(t)));
      },
      out.stats, &out.counters);
  return out;
}

TEST(Radau5, FifthOrderOnAProblemWithAKnownSolution) {
  // err ~ N^-p over the accepted steps N, from two tolerances far apart, on a grid too coarse
  // to limit the step (measured: 3.3e-6 in 35 steps at 1e-5, 9.2e-11 in 193 steps at 1e-10,
  // p = 6.1: a tolerance-proportional error control gives a little more than the order).
  const Grid grid{3, 5.0};
  const Outcome coarse = run_forced_decay(1e-5, grid), fine = run_forced_decay(1e-10, grid);
  const double p = std::log(coarse.max_error / fine.max_error) /
                   std::log(static_cast<double>(fine.stats.steps) / static_cast<double>(coarse.stats.steps));
  EXPECT_GT(p, 4.5) << coarse.max_error << " in " << coarse.stats.steps << " steps, " << fine.max_error
                    << " in " << fine.stats.steps;
  EXPECT_LT(fine.max_error, 10 * 1e-10);
}

TEST(Radau5, DenseOutputGivesTheGridWithoutExtraSteps) {
  // Many rows per step: the collocation polynomial (stage order 3) gives them, so the steps
  // are those of a grid with no interior rows, and the rows' error stays near the tolerance
  // (measured 2.4e-8 at 1e-9).
  const Outcome dense = run_forced_decay(1e-9, Grid{101, 0.05});
  const Outcome sparse = run_forced_decay(1e-9, Grid{2, 5.0});
  EXPECT_EQ(dense.stats.steps, sparse.stats.steps);
  EXPECT_EQ(dense.stats.rhs_evaluations, sparse.stats.rhs_evaluations);
  EXPECT_LT(dense.max_error, 100 * 1e-9);
}

// Van der Pol, Hairer & Wanner's scaling with eps = 1/mu^2 = 1e-6 (problem VDPOL of the Test
// Set, y(0) = (2, 0), on [0, 2]):  y1' = y2,  y2' = ((1 - y1^2) y2 - y1) / eps, integrated at
// abs = rel = 1e-10 with the given Jacobian rate and Newton tolerance.
struct VdpolRun {
  State2 end{};
  Stats stats;
  Radau5Counters counters;
};
VdpolRun run_vdpol(double jacobian_rate, double newton_tolerance) {
  const auto vdp = [](const State2& y, State2& d, double) {
    d[0] = y[1];
    d[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / 1e-6;
  };
  StepperSettings st = radau(1e-10, 1e-10);
  st.jacobian_rate = jacobian_rate;
  st.newton_tolerance = newton_tolerance;
  VdpolRun r;
  integrate_radau5(
      vdp, State2{2.0, 0.0}, st, Grid{2, 2.0},
      [&](const State2& y, double, int row) {
        if (row == 1) r.end = y;
      },
      r.stats, &r.counters);
  return r;
}

/// The Test Set's reference solution of VDPOL at t = 2, to 1e-9 relative.
void expect_vdpol_reference(const State2& end) {
  const State2 ref = {0.1706167732170483e1, -0.8928097010247975e0};
  EXPECT_LT(std::abs(end[0] - ref[0]) / std::abs(ref[0]), 1e-9) << end[0];
  EXPECT_LT(std::abs(end[1] - ref[1]) / std::abs(ref[1]), 1e-9) << end[1];
}

TEST(Radau5, VanDerPolMu1e6MatchesTheTestSetReference) {
  constexpr double kThet1e3 = radau5::kThet;
  // RADAU5's own Jacobian rate (0.001) and the project's default for the biped (0.03,
  // IntegratorConfig::jacobian_rate), both with RADAU5's own Newton tolerance: both meet the
  // reference.
  for (double rate : {kThet1e3, 0.03}) {
    SCOPED_TRACE(rate);
    const VdpolRun r = run_vdpol(rate, radau5::kRadau5Fnewt);
    // Measured (0.001): 3.2e-11 and 6.2e-11 relative in 2266 steps, 615 Jacobians.
    expect_vdpol_reference(r.end);
    // Stiff: an explicit method needs ~1e6 steps per unit of time; Radau some thousands, and
    // the Jacobian is reused across steps.
    EXPECT_LT(r.stats.steps, 5000);
    EXPECT_LT(r.counters.jacobians, r.stats.steps);
  }
}

TEST(Radau5, TheDefaultNewtonToleranceMeetsTheTestSetReferenceWithFewerIterations) {
  // The project's defaults for the biped (IntegratorConfig: Jacobian rate 0.03, Newton
  // tolerance 0.03) against RADAU5's own Newton tolerance (1.5e-4 at 1e-10).
  const VdpolRun own = run_vdpol(0.03, radau5::kRadau5Fnewt);
  const VdpolRun project = run_vdpol(0.03, 0.03);
  expect_vdpol_reference(own.end);
  expect_vdpol_reference(project.end);
  EXPECT_LT(project.counters.newton_iterations, own.counters.newton_iterations);
  RecordProperty("newton_iterations_radau5_own_vs_0.03",
                 std::to_string(own.counters.newton_iterations) + " " +
                     std::to_string(project.counters.newton_iterations));
}

// Robertson's chemical kinetics (problem ROBER of the Test Set) to t = 1e11.
TEST(Radau5, RobertsonMatchesTheTestSetReference) {
  const auto rober = [](const State3& y, State3& d, double) {
    d[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    d[2] = 3e7 * y[1] * y[1];
    d[1] = -d[0] - d[2];
  };
  const State3 ref = {0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050e+00};
  State3 end{};
  Stats stats;
  integrate_radau5(
      rober, State3{1.0, 0.0, 0.0}, radau(1e-14, 1e-8), Grid{2, 1e11},
      [&](const State3& y, double, int row) {
        if (row == 1) end = y;
      },
      stats);
  // Measured: 1.2e-6 relative on y1 and y2, 3.5e-14 on y3, in 621 steps.
  EXPECT_LT(std::abs(end[0] - ref[0]) / ref[0], 1e-5) << end[0];
  EXPECT_LT(std::abs(end[1] - ref[1]) / ref[1], 1e-5) << end[1];
  EXPECT_LT(std::abs(end[2] - ref[2]), 1e-10) << end[2];
  EXPECT_LT(stats.steps, 2000); // eleven decades of time
}

TEST(Radau5, NewtonFailureIsANamedIntegrationFailure) {
  // A right-hand side that turns to NaN for t > 0.5: every Newton iteration past it diverges,
  // the step is halved ten times, then the run ends as an IntegrationFailure (which simulate
  // records as integration_failed, like the other steppers' failures).
  const auto nan_after = [](const State1& x, State1& d, double t) { d[0] = t > 0.5 ? std::nan("") : -x[0]; };
  Stats stats;
  int rows = 0;
  try {
    integrate_on_grid(
        nan_after, State1{1.0}, radau(1e-8, 1e-8), Grid{11, 0.2}, [&](const State1&, double, int) { ++rows; },
        stats);
    FAIL() << "no failure";
  } catch (const IntegrationFailure& f) {
    const std::string what = f.what();
    EXPECT_TRUE(what.rfind("Newton iteration of radau5 failed", 0) == 0 ||
                what.rfind("step size underflow", 0) == 0)
        << what;
  }
  EXPECT_EQ(rows, 3); // t = 0, 0.2, 0.4
}

TEST(Radau5, ARefusedNewtonIterateIsRetriedWithASmallerStep) {
  // f refuses (throws) the state y > 1.05, which the solution y = (sin t + cos t)/2 + e^-t/2
  // of forced_decay never reaches (max 1.0 at t = 0) but a Newton iterate may: here f
  // refuses its 40th evaluation whatever the state, once.  The step is retried and the run
  // ends as accurately as without the refusal.
  int calls = 0;
  const auto flaky = [&](const State1& x, State1& d, double t) {
    if (++calls == 40) throw std::domain_error("refused iterate");
    forced_decay(x, d, t);
  };
  double max_error = 0.0;
  Stats stats;
  Radau5Counters c;
  integrate_radau5(
      flaky, State1{1.0}, radau(1e-9, 1e-9), Grid{11, 0.5},
      [&](const State1& x, double t, int) {
        max_error = std::max(max_error, std::abs(x[0] - forced_decay_exact(t)));
      },
      stats, &c);
  EXPECT_GT(calls, 40);
  EXPECT_GE(c.unexpected, 1); // the refusal counted as a failed Newton iteration
  EXPECT_LT(max_error, 100 * 1e-9);
}

TEST(Radau5, APersistentRefusalEndsWithTheRefusalItself) {
  // f refuses every state past t = 0.5: the solution really leaves f's domain, so after
  // kMaxUnexpected halvings the run ends with f's own exception (for the biped: its named
  // status, e.g. singular at a straight knee), not with a generic integration failure.
  const auto bounded = [](const State1& x, State1& d, double t) {
    if (t > 0.5) throw std::domain_error("outside the domain");
    d[0] = -x[0];
  };
  Stats stats;
  int rows = 0;
  EXPECT_THROW(integrate_on_grid(
                   bounded, State1{1.0}, radau(1e-8, 1e-8), Grid{11, 0.2},
                   [&](const State1&, double, int) { ++rows; }, stats),
               std::domain_error);
  EXPECT_EQ(rows, 3); // t = 0, 0.2, 0.4
}

/// A scalar right-hand side with a batched evaluation (radau5::HasBatch) that is n calls of it
/// in order, `attempted` as FusedClosedLoop::rhs_batch sets it.
template <class F> struct Batched {
  F f;
  void operator()(const State1& x, State1& d, double t) const { f(x, d, t); }
  void batch(const State1* x, State1* d, const double* t, int n, int& attempted) const {
    for (int i = 0; i < n; ++i) {
      attempted = i + 1;
      f(x[i], d[i], t[i]);
    }
  }
};

TEST(Radau5, ABatchedSystemTakesTheSameStepsAndFailsTheSameWay) {
  // With a batched evaluation, f(y_n) of an accepted step travels in the next call of f.batch
  // (lane 0 before the Jacobian's first columns or the first Newton iteration's stages,
  // radau5.md), so the evaluations come in the same order as the scalar system's.  f refuses
  // its n-th evaluation, once, for every n up to 120: the batched and the scalar system give
  // the same rows, the same counts and the same outcome -- a refused Newton iterate retried
  // with a smaller step, or a refused f(y_n) or Jacobian column that ends the run with it.
  int thrown = 0, retried = 0;
  for (int n = 1; n <= 120; ++n) {
    SCOPED_TRACE(n);
    struct Run {
      std::string what;
      Stats stats;
      std::vector<double> rows;
    };
    const auto run = [n](auto make_system) {
      Run r;
      int calls = 0;
      const auto refusing = [&calls, n](const State1& x, State1& d, double t) {
        if (++calls == n) throw std::domain_error("refused evaluation " + std::to_string(n));
        forced_decay(x, d, t);
      };
      try {
        integrate_on_grid(
            make_system(refusing), State1{1.0}, radau(1e-9, 1e-9), Grid{11, 0.5},
            [&](const State1& x, double, int) { r.rows.push_back(x[0]); }, r.stats);
      } catch (const std::domain_error& e) {
        r.what = e.what();
      }
      return r;
    };
    const Run scalar = run([](auto f) { return f; });
    const Run batched = run([](auto f) { return Batched<decltype(f)>{f}; });
    EXPECT_EQ(batched.what, scalar.what);
    EXPECT_EQ(batched.rows, scalar.rows);
    EXPECT_EQ(batched.stats.steps, scalar.stats.steps);
    EXPECT_EQ(batched.stats.rhs_evaluations, scalar.stats.rhs_evaluations);
    ++(scalar.what.empty() ? retried : thrown);
  }
  // Both outcomes occur: the test is not empty.
  EXPECT_GT(thrown, 10);
  EXPECT_GT(retried, 10);
}

TEST(Radau5, StepBudgetAndSingularityAreTheDriversFailures) {
  StepperSettings s = radau(1e-8, 1e-8);
  s.max_steps = 5;
  Stats stats;
  EXPECT_THROW(integrate_on_grid(
                   forced_decay, State1{1.0}, s, Grid{11, 0.2}, [](const State1&, double, int) {}, stats),
               IntegrationFailure);
  EXPECT_EQ(stats.steps, 6);
  const auto singular = [](const State1&, State1& d, double t) { d[0] = 1.0 / (1.0 - t); };
  Stats s2;
  int rows = 0;
  try {
    integrate_on_grid(
        singular, State1{0.0}, radau(1e-8, 1e-8), Grid{11, 0.2}, [&](const State1&, double, int) { ++rows; },
        s2);
    FAIL() << "no failure";
  } catch (const IntegrationFailure& f) {
    EXPECT_NE(std::string(f.what()).find("at t = 1 s"), std::string::npos) << f.what();
  }
  EXPECT_EQ(rows, 5);
}

} // namespace
} // namespace bipedmc::ode

namespace bipedmc {
namespace {

StudyConfig paper_with(const std::string& stepper, double tol) {
  StudyConfig s = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml");
  s.integrator.stepper = stepper;
  s.integrator.rhs = "reference"; // the readable model (the study's default is the fused one)
  s.integrator.abs_tol = s.integrator.rel_tol = tol;
  return s;
}

SampleMetrics paper_metrics(const std::string& stepper, double tol) {
  const StudyConfig s = paper_with(stepper, tol);
  const SimulationResult r = simulate(s);
  SampleMetrics m;
  compute_metrics(r, m);
  return m;
}

TEST(Radau5PaperCase, EveryMetricWithin1e4OfDopri5At1e12) {
  const SampleMetrics ref = paper_metrics("dopri5", 1e-12);
  // At 1e-9 (65 steps) the worst metric, max|de/dt| of theta_3, is 3.0e-5 relative; at 1e-7
  // (33 steps) it is 5.0e-4 (bipedmc_sundials_compare, results/performance.md).
  const SampleMetrics m = paper_metrics("radau5", 1e-9);
  ASSERT_EQ(m.status, ref.status);
  for (int k = 0; k < kNumMetrics; ++k) {
    const Metric metric = static_cast<Metric>(k);
    if (metric == kSteps || metric == kRhsEvaluations || metric == kWallTime) continue;
    for (int col = 0; col < kMetrics[static_cast<size_t>(k)].cols; ++col) {
      const double a = m.at(metric, col), b = ref.at(metric, col);
      if (std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a)) << kMetrics[static_cast<size_t>(k)].name << "[" << col << "]";
        continue;
      }
      // Relative, with an absolute floor for metrics at rounding level.
      EXPECT_LE(std::abs(a - b), 1e-4 * std::abs(b) + 1e-12)
          << kMetrics[static_cast<size_t>(k)].name << "[" << col << "]: " << a << " vs " << b;
    }
  }
  // The point of the stiff method: far fewer steps than dopri5 at the same tolerance.
  const SampleMetrics d = paper_metrics("dopri5", 1e-7);
  EXPECT_LT(m.at(kSteps), d.at(kSteps) / 3);
}

} // namespace
} // namespace bipedmc
