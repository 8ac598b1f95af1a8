// Closed-loop identities: exact tracking with an exact model, the boundary-layer bound with
// the paper's model error, the constraint (1) along the motion, agreement of the reduced and
// the full (DAE) formulation, failure reporting, and the chattering that tanh removes.
#include <cmath>
#include <cstring>
#include <string>

#include <boost/numeric/odeint.hpp>
#include <gtest/gtest.h>

#include "io/study_file.hpp"
#include "metric_accuracy.hpp"
#include "model/kinematics.hpp"
#include "sim/dae_closed_loop.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {
namespace {

/// The committed study on the integrator these tests were written for, dopri5 at 1e-7 with the
/// reference right-hand side (the studies' own before issue #13; they now use the default).
StudyConfig study(const std::string& name) {
  return with_previous_integrator(load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml"));
}

/// Total variation of every actuator torque over the output grid [N m], summed over actuators.
double torque_total_variation(const SimulationResult& r) {
  return (r.tau.bottomRows(r.tau.rows() - 1) - r.tau.topRows(r.tau.rows() - 1)).cwiseAbs().sum();
}

TEST(ClosedLoop, NominalTracksReferenceToIntegrationAccuracy) {
  const SimulationResult r = simulate(study("nominal"));
  ASSERT_EQ(r.status, SimStatus::kOk) << r.message;
  ASSERT_EQ(r.t.size(), 101);
  // With an exact model, s(0) = 0 and s_dot = -k(s): s stays 0, so e stays 0 up to the
  // integrator tolerance (1e-10); 1e-6 m (rad) is the requirement.
  EXPECT_LT(r.e.cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r.s.cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ClosedLoop, PaperCaseStaysInBoundaryLayerAndMeetsTrackingBound) {
  const StudyConfig st = study("paper");
  const SimulationResult r = simulate(st);
  ASSERT_NE(r.status, SimStatus::kIntegrationFailed) << r.message;
  ASSERT_EQ(r.t.size(), 101);
  for (int i = 0; i < kNumCoords; ++i) {
    // Once |s_i| <= eps_i for all t (s(0) = 0 here, so there is no reaching phase), e_i is s_i
    // filtered by 1/(D + Lambda)^2 * D, whose impulse response (1 - Lambda t) exp(-Lambda t)
    // has L1 norm 2 / (e Lambda): |e_i| <= 2 eps_i / (e Lambda_i)   (src/control/README.md).
    const double eps = st.controller.epsilon[i];
    const double bound = 2.0 * eps / (std::exp(1.0) * st.controller.Lambda[i]);
    EXPECT_LE(r.s.col(i).cwiseAbs().maxCoeff(), eps) << "coordinate " << i << " left the boundary layer";
    EXPECT_LE(r.e.col(i).cwiseAbs().maxCoeff(), bound) << "coordinate " << i;
    // The error is real (the model is 40 % off): the bound is not met trivially.
    EXPECT_GT(r.e.col(i).cwiseAbs().maxCoeff(), 1e-9) << "coordinate " << i;
  }
}

// integral_start = "sliding" (issue #28): int e(0) = -(e_dot(0) + 2 Lambda e(0)) / Lambda^2, so
// s(0) = 0 to rounding for any initial error, on the fast path, the reference right-hand side
// and the sampled-data loop; the paper's start gives s(0) = e_dot(0) + 2 Lambda e(0).  Without an
// initial error both starts are the same run, bit for bit (src/control/README.md).
TEST(ClosedLoop, SlidingIntegralStartPutsTheMotionOnTheSurface) {
  const StudyConfig paper = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml");
  const Vec3 pe(1.0e-3, -2.0e-3, 3.0e-3), pde(1.0e-2, -5.0e-3, 2.0e-2);
  for (const std::string variant : {"fused", "reference", "sampled"}) {
    StudyConfig st = paper;
    if (variant == "reference") st.integrator.rhs = "reference";
    if (variant == "sampled") st.implementation.control_rate = 1000.0;
    st.initial.p_error = pe;
    st.initial.p_dot_error = pde;
    StudyConfig zero = st;
    st.controller.integral_start = IntegralStart::kSliding;
    const SimulationResult r = simulate(st), r0 = simulate(zero);
    ASSERT_GT(r.t.size(), 0) << variant << ": " << r.message;
    ASSERT_GT(r0.t.size(), 0) << variant << ": " << r0.message;
    for (int i = 0; i < kNumCoords; ++i) {
      const double s0 = pde[i] + 2.0 * st.controller.Lambda[i] * pe[i];
      EXPECT_LE(std::abs(r.s(0, i)), 1e-12 * std::abs(s0)) << variant << " coordinate " << i;
      EXPECT_NEAR(r0.s(0, i), s0, 1e-12 * std::abs(s0)) << variant << " coordinate " << i;
    }
    // Without an initial error: the same run whatever the start.
    StudyConfig none = paper, none_sliding = paper;
    if (variant == "reference") none.integrator.rhs = none_sliding.integrator.rhs = "reference";
    if (variant == "sampled")
      none.implementation.control_rate = none_sliding.implementation.control_rate = 1000.0;
    none_sliding.controller.integral_start = IntegralStart::kSliding;
    const SimulationResult a = simulate(none), b = simulate(none_sliding);
    ASSERT_EQ(a.t.size(), b.t.size()) << variant;
    EXPECT_EQ(std::memcmp(a.e.data(), b.e.data(), sizeof(double) * static_cast<size_t>(a.e.size())), 0)
        << variant;
    EXPECT_EQ(std::memcmp(a.tau.data(), b.tau.data(), sizeof(double) * static_cast<size_t>(a.tau.size())), 0)
        << variant;
    EXPECT_EQ(std::memcmp(a.s.data(), b.s.data(), sizeof(double) * static_cast<size_t>(a.s.size())), 0)
        << variant;
  }
}

TEST(ClosedLoop, ConstraintHoldsAlongTheWholePhase) {
  for (const char* name : {"nominal", "paper"}) {
    const SimulationResult r = simulate(study(name));
    ASSERT_EQ(r.t.size(), 101) << name;
    for (int k = 0; k < r.t.size(); ++k) {
      const Vec5 theta = r.theta.row(k).transpose();
      EXPECT_LT(constraint_residual(r.true_params, theta).norm(), 1e-9) << name << " t = " << r.t[k];
      const Vec5 theta_dot = r.theta_dot.row(k).transpose();
      EXPECT_LT((constraint_jacobian(r.true_params, theta) * theta_dot).norm(), 1e-9) << name;
    }
  }
}

TEST(ClosedLoop, ReducedAndDaeFormulationsAgree) {
  namespace odeint = boost::numeric::odeint;
  // Both formulations integrated tightly: the test compares formulations, not tolerances.
  StudyConfig st = study("paper");
  st.integrator.abs_tol = st.integrator.rel_tol = 1e-11;
  const SimulationResult reduced = simulate(st);
  const SimulationSetup setup = make_setup(st, st.perturbation.mode, st.perturbation.errors);
  const SlidingModeController controller(setup.estimate, setup.controller);
  const DaeClosedLoop dae(setup.plant, controller, setup.reference);
  const ReferencePoint r0 = setup.reference.at(0.0);
  DaeState x = DaeClosedLoop::consistent_state(setup.plant, r0.p, r0.p_dot);
  ControllerWorkspace ws;
  auto system = [&](const DaeState& xs, DaeState& dxdt, double t) { dae.rhs(xs, dxdt, t, ws); };
  auto stepper = odeint::make_dense_output(1e-11, 1e-11, odeint::runge_kutta_dopri5<DaeState>());
  std::vector<double> times(reduced.t.data(), reduced.t.data() + reduced.t.size());
  int k = 0;
  double max_theta_diff = 0.0, max_drift = 0.0;
  odeint::integrate_times(
      stepper, system, x, times.begin(), times.end(), 1e-4, [&](const DaeState& xs, double) {
        const Vec5 theta = Eigen::Map<const Vec5>(xs.data() + kDaeTheta);
        max_theta_diff =
            std::max(max_theta_diff, (theta - reduced.theta.row(k).transpose()).cwiseAbs().maxCoeff());
        max_drift = std::max(max_drift, constraint_residual(setup.plant.params, theta).norm());
        ++k;
      });
  ASSERT_EQ(k, reduced.t.size());
  // Both are integrated to ~1e-11: the difference is integration error, not modelling.
  EXPECT_LT(max_theta_diff, 1e-7);
  // The DAE formulation only keeps the constraint up to its drift; the reduced one exactly.
  EXPECT_LT(max_drift, 1e-9);
}

TEST(ClosedLoop, SameStudyGivesBitIdenticalResults) {
  const StudyConfig st = study("paper");
  const SimulationResult a = simulate(st), b = simulate(st);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.tau, b.tau);
  EXPECT_EQ(a.grf_rear, b.grf_rear);
}

TEST(ClosedLoop, UnreachableReferenceIsReportedNotNaN) {
  StudyConfig st = study("nominal");
  // Lift the hip above what the legs can span (l1 + l2 = 0.634 m) half-way through the DSP.
  st.reference.y_h.end = 0.70;
  st.controller.alpha_from_epsilon = false; // the design itself would refuse the reference
  const SimulationSetup setup{make_model(st.robot), make_model(st.robot),       st.controller,
                              Vec3::Zero(),         DspReference(st.reference), ImplementationConfig{},
                              SensingStream{}};
  const SimulationResult r = simulate(setup, st.initial, st.integrator);
  EXPECT_EQ(r.status, SimStatus::kUnreachable);
  EXPECT_NE(r.message.find("cannot reach"), std::string::npos) << r.message;
  EXPECT_GT(r.t.size(), 0);
  EXPECT_LT(r.t.size(), 101);
  EXPECT_TRUE(r.theta.allFinite());
  EXPECT_TRUE(r.tau.allFinite());
}

TEST(ClosedLoop, ShortPlantLegsStraightenTheKneeAndAreReportedSingular) {
  StudyConfig st = study("nominal");
  st.perturbation.mode = UncertaintyMode::kPlantVariation;
  st.perturbation.errors.l.setConstant(-0.1); // legs 10 % shorter than the reference assumes
  const SimulationResult r = simulate(st);
  // The hip path needs 94 % of the nominal leg length, i.e. 105 % of the short one: the
  // knee straightens part-way through, before the integrator can lose accuracy.
  EXPECT_EQ(r.status, SimStatus::kSingular) << r.message;
  EXPECT_NE(r.message.find("straight knee"), std::string::npos) << r.message;
  EXPECT_TRUE(r.theta.allFinite());
  EXPECT_TRUE(r.mu_required.allFinite() || r.status != SimStatus::kOk);
}

TEST(ClosedLoop, TanhRemovesTheChatteringOfSign) {
  StudyConfig smooth = study("paper");
  StudyConfig sign = smooth;
  sign.controller.switching = Switching::kSign;
  // The discontinuous law needs a fixed step: an error-controlled stepper would shrink its
  // step at every switch.  Both runs use the same fixed step so only the law differs.
  for (StudyConfig* st : {&smooth, &sign}) {
    st->integrator.stepper = "rk4";
    st->integrator.dt_fixed = 1e-5;
  }
  // sgn lifts the rear foot within 1 ms; the chattering is that of the law on the model with the
  // contact held, to the end of the DSP (AfterFailure::kHoldContact).
  const SimulationResult a = simulate(smooth, {}, AfterFailure::kHoldContact),
                         b = simulate(sign, {}, AfterFailure::kHoldContact);
  ASSERT_EQ(a.t.size(), 101) << a.message;
  ASSERT_EQ(b.t.size(), 101) << b.message;
  const double tv_tanh = torque_total_variation(a), tv_sign = torque_total_variation(b);
  RecordProperty("tv_tanh", std::to_string(tv_tanh));
  RecordProperty("tv_sign", std::to_string(tv_sign));
  std::cout << "torque total variation over the DSP: tanh " << tv_tanh << " N m, sign " << tv_sign
            << " N m\n";
  EXPECT_GT(tv_sign, 10.0 * tv_tanh);
}

} // namespace
} // namespace bipedmc
