// The fused design along the reference (max_nu_along_reference_fused, sim/fused_model.hpp) that
// make_setup uses with integrator.rhs = "fused", against the reference max_nu_along_reference:
// C_hat = (X^T D X)^-1 X^T equal to the reduced model's C of (13); nu of (20) and alpha of (21)
// equal to 1e-12 relative on the studies and on random parameter
// errors (both uncertainty modes, alpha designed and given); the same DesignError kind and
// message, or the same skipped points, where the estimated model cannot reach the reference,
// also at the reach boundary where the two inverse kinematics round differently; a whole
// simulate gives the reference's status and metrics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "campaign/sample_metrics.hpp"
#include "control/lyapunov_design.hpp"
#include "io/study_file.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"
#include "sim/fused_model.hpp"
#include "sim/simulate.hpp"

#include "fused_sample_check.hpp"
#include "metric_accuracy.hpp"
#include "random_errors.hpp"

namespace bipedmc {
namespace {

/// The committed study on the integrator these tests were written for, dopri5 at 1e-7 with the
/// reference right-hand side (the studies' own before issue #13; they now use the default).
StudyConfig study(const std::string& name) {
  return with_previous_integrator(load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml"));
}

using test::random_errors;

/// The largest relative difference seen by expect_relative (reported as a test property).
double worst_relative = 0.0;

/// |a_i - b_i| <= tol |b_i| for each i (b_i = 0: a_i = 0 exactly).
void expect_relative(const Vec3& a, const Vec3& b, double tol, const std::string& what) {
  for (int i = 0; i < kNumCoords; ++i) {
    EXPECT_LE(std::abs(a[i] - b[i]), tol * std::abs(b[i]))
        << what << "[" << i << "]: " << a[i] << " vs " << b[i];
    if (b[i] != 0.0) worst_relative = std::max(worst_relative, std::abs(a[i] - b[i]) / std::abs(b[i]));
  }
}

/// What make_setup returns or throws for one path.
struct Outcome {
  std::optional<SimulationSetup> setup;
  bool design_error = false;
  DesignError::Kind kind = DesignError::Kind::kInfeasible;
  std::string message;
};

Outcome setup_of(StudyConfig st, const std::string& rhs, UncertaintyMode mode, const RelativeErrors& E) {
  st.integrator.rhs = rhs;
  Outcome o;
  try {
    o.setup.emplace(make_setup(st, mode, E));
  } catch (const DesignError& e) {
    o.design_error = true;
    o.kind = e.kind();
    o.message = e.what();
  }
  return o;
}

/// make_setup with rhs = fused against rhs = reference: both succeed with nu and alpha equal to
/// 1e-12 relative, or both throw DesignError of the same kind and message.  Returns the outcome
/// kind: 0 set up, 1 unreachable, 2 infeasible.
int expect_same_setup(const StudyConfig& st, UncertaintyMode mode, const RelativeErrors& E) {
  const Outcome ref = setup_of(st, "reference", mode, E);
  const Outcome fus = setup_of(st, "fused", mode, E);
  EXPECT_EQ(fus.design_error, ref.design_error) << ref.message << " | " << fus.message;
  if (ref.design_error || fus.design_error) {
    EXPECT_EQ(fus.kind, ref.kind);
    EXPECT_EQ(fus.message, ref.message);
    return ref.kind == DesignError::Kind::kUnreachable ? 1 : 2;
  }
  expect_relative(fus.setup->nu, ref.setup->nu, 1e-12, "nu");
  expect_relative(fus.setup->controller.alpha, ref.setup->controller.alpha, 1e-12, "alpha");
  // Everything else of the setup is the same, bit for bit.
  EXPECT_EQ(fus.setup->estimate.params.l, ref.setup->estimate.params.l);
  EXPECT_EQ(fus.setup->controller.sigma, ref.setup->controller.sigma);
  if (!st.controller.alpha_from_epsilon) {
    EXPECT_EQ(fus.setup->controller.alpha, ref.setup->controller.alpha);
  }
  return 0;
}

/// max_{i,j} |A_ij - B_ij| / max_{i,j} |B_ij|.
double matrix_error(const Mat35& A, const Mat35& B) {
  return (A - B).cwiseAbs().maxCoeff() / B.cwiseAbs().maxCoeff();
}

TEST(FusedSetup, TaskSpaceInputMatrixEqualsTheReducedModelsC) {
  // C = (X^T D X)^-1 X^T (fused::task_space_input_matrix) against C of evaluate_reduced_dynamics
  // (13) and fused::InputMatrix (the closed loop's) at the estimate's configuration of every
  // reference point, for random estimates; C is a function of the angles alone, so theta_dot
  // (random here) must not matter.
  const StudyConfig st = study("paper");
  const DspReference reference(st.reference);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  int compared = 0;
  double worst = 0.0;
  for (int n = 0; n < 10; ++n) {
    const BipedModel estimate = make_model(perturbed(st.robot, random_errors(rng)));
    const fused::ModelSide side = fused::side_of(estimate);
    for (int k = 0; k <= 100; ++k) {
      const Vec3 p = reference.at(reference.duration() * k / 100).p;
      const InverseKinematics ik = inverse_kinematics(estimate.params, p);
      fused::Trig tr;
      const bool algebraic = fused::algebraic_ik(side.l, estimate.params.L, p, tr);
      ASSERT_EQ(algebraic, ik.status == KinematicStatus::kOk);
      if (!algebraic) continue;
      Vec5 theta_dot;
      for (int i = 0; i < kNumLinks; ++i)
        theta_dot[i] = normal(rng);
      ReducedDynamics rd;
      evaluate_reduced_dynamics(estimate, ik.theta, theta_dot, rd);
      Mat35 C;
      ASSERT_TRUE(fused::task_space_input_matrix(side, tr, C));
      fused::InputMatrix in;
      ASSERT_TRUE(in.compute(side, tr));
      EXPECT_LE(matrix_error(C, rd.C), 1e-12);
      EXPECT_LE(matrix_error(in.C, rd.C), 1e-12);
      worst = std::max(worst, matrix_error(C, rd.C));
      ++compared;
    }
  }
  EXPECT_GT(compared, 900);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", worst);
  RecordProperty("worst_relative_C", buf);
}

TEST(FusedSetup, StudiesGiveTheReferenceNuAndAlpha) {
  for (const char* name : {"nominal", "paper", "paper_friction_optimal"}) {
    for (bool design : {true, false}) {
      for (UncertaintyMode mode : {UncertaintyMode::kModelError, UncertaintyMode::kPlantVariation}) {
        SCOPED_TRACE(std::string(name) + (design ? " designed" : " given") + " " + to_string(mode));
        StudyConfig st = study(name);
        st.controller.alpha_from_epsilon = design;
        EXPECT_EQ(expect_same_setup(st, mode, st.perturbation.errors), 0);
        // The design along the reference directly, nu nonzero (the test is not empty).
        const BipedParams varied = perturbed(st.robot, st.perturbation.errors);
        const BipedModel estimate = make_model(mode == UncertaintyMode::kModelError ? varied : st.robot);
        const DspReference reference(st.reference);
        const Vec3 want = max_nu_along_reference(estimate, st.controller, reference);
        const Vec3 got = max_nu_along_reference_fused(estimate, st.controller, reference);
        EXPECT_GT(want.minCoeff(), 0.0);
        expect_relative(got, want, 1e-12, "nu");
      }
    }
  }
}

TEST(FusedSetup, RandomErrorsGiveTheReferenceNuAndAlpha) {
  const StudyConfig base = study("paper");
  std::mt19937_64 rng(20261215);
  int set_up = 0;
  worst_relative = 0.0;
  for (int n = 0; n < 50; ++n) {
    const RelativeErrors E = random_errors(rng);
    for (bool design : {true, false}) {
      for (UncertaintyMode mode : {UncertaintyMode::kModelError, UncertaintyMode::kPlantVariation}) {
        SCOPED_TRACE("draw " + std::to_string(n) + (design ? " designed " : " given ") + to_string(mode));
        StudyConfig st = base;
        st.controller.alpha_from_epsilon = design;
        set_up += expect_same_setup(st, mode, E) == 0;
      }
    }
  }
  EXPECT_GT(set_up, 150); // of 200: nearly every draw is feasible
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", worst_relative);
  RecordProperty("worst_relative_nu_alpha", buf);
}

/// Every link shorter by the factor (1 - s) in the estimate (model_error).
RelativeErrors shorter_links(double s) {
  RelativeErrors E;
  E.l.setConstant(-s);
  return E;
}

TEST(FusedSetup, UnreachableReferenceGivesTheSameErrorOrTheSameSkippedPoints) {
  StudyConfig st = study("paper");
  for (bool design : {true, false}) {
    SCOPED_TRACE(design ? "designed" : "given");
    st.controller.alpha_from_epsilon = design;
    // A huge length error: no reference point reachable (nu = 0 when alpha is given).
    EXPECT_EQ(expect_same_setup(st, UncertaintyMode::kModelError, shorter_links(0.5)), design ? 1 : 0);
    // Longer links: the knees straighten before the reach is exceeded... or the legs reach
    // too far; either way the fused path must agree.
    RelativeErrors longer;
    longer.l.setConstant(0.6);
    expect_same_setup(st, UncertaintyMode::kModelError, longer);
  }
  // The boundary: the shortening s at which the first reference point leaves the estimate's
  // reach, by bisection to 1e-15; just below it the largest reach is within rounding of 1 (the
  // fused path leaves those points to the reference inverse kinematics), just above it part of
  // the reference is reachable and part not.
  st.controller.alpha_from_epsilon = true;
  const auto reachable = [&](double s) {
    return !setup_of(st, "reference", UncertaintyMode::kModelError, shorter_links(s)).design_error;
  };
  double lo = 0.0, hi = 0.5;
  ASSERT_TRUE(reachable(lo));
  ASSERT_FALSE(reachable(hi));
  while (hi - lo > 1e-15) {
    const double mid = 0.5 * (lo + hi);
    (reachable(mid) ? lo : hi) = mid;
  }
  for (double s : {lo, hi, hi + 1e-12, hi + 1e-6, hi + 1e-3}) {
    for (bool design : {true, false}) {
      SCOPED_TRACE("s = " + std::to_string(s) + (design ? " designed" : " given"));
      st.controller.alpha_from_epsilon = design;
      const int kind = expect_same_setup(st, UncertaintyMode::kModelError, shorter_links(s));
      if (design && s > lo) {
        EXPECT_EQ(kind, 1);
      }
      if (!design) {
        EXPECT_EQ(kind, 0);
      }
    }
  }
  // Just below the boundary the closest points are within rounding of the straight-knee (or
  // reach) test: the fused path leaves them to the reference, and nu is still the reference's.
  {
    const BipedModel estimate = make_model(perturbed(st.robot, shorter_links(lo)));
    const DspReference reference(st.reference);
    int referred = 0;
    const Vec3 got =
        max_nu_along_reference_fused(estimate, st.controller, reference, 101, Reach::kRequired, &referred);
    EXPECT_GE(referred, 1);
    EXPECT_LE(referred, 5);
    expect_relative(got, max_nu_along_reference(estimate, st.controller, reference), 1e-12,
                    "nu at the boundary");
  }
  // Above the boundary with alpha given the skipped points leave a nonzero nu (part reachable).
  st.controller.alpha_from_epsilon = false;
  const Outcome partial = setup_of(st, "fused", UncertaintyMode::kModelError, shorter_links(hi + 1e-6));
  ASSERT_TRUE(partial.setup);
  EXPECT_GT(partial.setup->nu.minCoeff(), 0.0);
}

/// A whole sample (tests/fused_sample_check.hpp); an ok one compares more than 20 metrics.
SimStatus expect_same_sample(const StudyConfig& st) {
  int compared = 0;
  test::WorstMetric worst;
  const SimStatus status = test::expect_fused_sample_as_reference(st, compared, worst);
  if (status == SimStatus::kOk) {
    EXPECT_GT(compared, 20);
  }
  return status;
}

TEST(FusedSetup, WholeSimulationGivesTheReferenceStatusAndMetrics) {
  for (const char* name : {"nominal", "paper"}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(expect_same_sample(study(name)), SimStatus::kOk);
  }
  // Random errors with alpha designed from epsilon, both modes (a draw whose design fails
  // throws from make_setup on both paths alike, tested above, and is drawn again).
  std::mt19937_64 rng(7);
  int ok = 0, compared = 0;
  for (int n = 0; n < 20 && compared < 6; ++n) {
    StudyConfig st = study("paper");
    st.controller.alpha_from_epsilon = true;
    st.perturbation.mode = n % 2 ? UncertaintyMode::kPlantVariation : UncertaintyMode::kModelError;
    st.perturbation.errors = random_errors(rng);
    if (setup_of(st, "reference", st.perturbation.mode, st.perturbation.errors).design_error) continue;
    SCOPED_TRACE("draw " + std::to_string(n));
    ok += expect_same_sample(st) == SimStatus::kOk;
    ++compared;
  }
  EXPECT_EQ(compared, 6);
  EXPECT_GE(ok, 3);
}

} // namespace
} // namespace bipedmc
