// The default integrator (IntegratorConfig{}: radau5 with the fused right-hand side at
// 1e-10, Jacobian rate 0.03 -- issue #13's fast path) against dopri5 at 1e-12 with the
// reference right-hand side: the accuracy bar (tests/metric_accuracy.hpp) on the
// nominal, paper, friction-optimal and min-actuator-torque studies and on campaign samples of
// paper_symmetric.toml, and the failure paths (straight knee, unreachable reference, contact
// loss) end with the named statuses dopri5 gives (the Newton iteration's own failures:
// tests/test_radau5.cpp).
// The full comparison (200 samples of paper.toml and paper_symmetric.toml) is
// results/work_precision.md, "The fast path".

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

#include "metric_accuracy.hpp"

namespace bipedmc {
namespace {

/// The committed study on the integrator these tests were written for, dopri5 at 1e-7 with the
/// reference right-hand side (the studies' own before issue #13; they now use the default).
StudyConfig study(const std::string& name) {
  return with_previous_integrator(load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml"));
}

/// The study with the default integrator (what the committed studies use since issue #13).
StudyConfig fast(const StudyConfig& s) {
  return with_default_integrator(s);
}

/// The reference of the bar: dopri5 at 1e-12, reference right-hand side.
StudyConfig exact(StudyConfig s) {
  s.integrator.stepper = "dopri5";
  s.integrator.rhs = "reference";
  s.integrator.abs_tol = s.integrator.rel_tol = 1e-12;
  return s;
}

SampleMetrics metrics_of(const StudyConfig& s) {
  SampleMetrics m;
  compute_metrics(simulate(s), m);
  return m;
}

TEST(FastPath, IsTheDefaultIntegrator) {
  const IntegratorConfig d;
  EXPECT_EQ(d.stepper, "radau5");
  EXPECT_EQ(d.rhs, "fused");
  // Every committed study of the continuous-time loop runs on it: none pins another stepper,
  // right-hand side or tolerance.  (The sampled-data studies keep the integrator of their
  // results: that mode integrates with Cash-Karp between control instants whatever the stepper.)
  int n = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(BIPEDMC_SOURCE_DIR) + "/studies")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    const StudyConfig s = load_study(entry.path().string());
    if (s.implementation.sampled()) continue;
    const IntegratorConfig& i = s.integrator;
    EXPECT_EQ(i.stepper, d.stepper);
    EXPECT_EQ(i.rhs, d.rhs);
    EXPECT_EQ(i.abs_tol, d.abs_tol);
    EXPECT_EQ(i.rel_tol, d.rel_tol);
    EXPECT_EQ(i.jacobian_rate, d.jacobian_rate);
    EXPECT_EQ(i.newton_tolerance, d.newton_tolerance);
    ++n;
  }
  EXPECT_EQ(n, 10);
}

TEST(FastPath, EveryMetricWithinTheBarOnTheStudies) {
  for (const char* name : {"nominal", "paper", "paper_friction_optimal", "paper_min_actuator_torque"}) {
    SCOPED_TRACE(name);
    const SampleMetrics ref = metrics_of(exact(study(name)));
    const SampleMetrics m = metrics_of(fast(study(name)));
    ASSERT_EQ(m.status, ref.status);
    WorstError bar, all;
    metric_errors(m, ref, "", bar, all);
    EXPECT_LE(all.value, 1e-4) << all.which;
    // The point of the fast path: fewer than half of dopri5 1e-7's right-hand sides (880-995
    // against 2329-2857).
    const SampleMetrics d = metrics_of(study(name));
    EXPECT_LT(m.at(kRhsEvaluations), d.at(kRhsEvaluations) / 2.0);
  }
}

TEST(FastPath, EveryMetricWithinTheBarOnCampaignSamples) {
  // paper_symmetric.toml: errors of either sign, the harder of the two campaigns for the bar.
  const StudyConfig base = study("paper_symmetric");
  const Sampler sampler(base.campaign.design, base.uncertainty, base.campaign.samples, base.campaign.seed);
  const StudyConfig f = fast(base), x = exact(base);
  WorstError bar, all;
  for (long i = 0; i < 12; ++i) {
    std::string msg_a, msg_b;
    const SampleMetrics m = evaluate_sample(f, sampler.sample(i), msg_a);
    const SampleMetrics ref = evaluate_sample(x, sampler.sample(i), msg_b);
    ASSERT_EQ(m.status, ref.status) << "sample " << i << ": " << msg_a << " / " << msg_b;
    metric_errors(m, ref, " (" + std::to_string(i) + ")", bar, all);
  }
  EXPECT_LE(bar.value, 1e-4) << bar.which;
  EXPECT_LE(all.value, 1e-4) << all.which;
}

/// The reason of a failure message "t = ... s, p = (...): reason", without the time and state
/// at which each stepper happened to evaluate the failing configuration.
std::string reason(const std::string& message) {
  return message.substr(message.find("): ") + 3);
}

TEST(FastPath, StraightKneeEndsAsSingularLikeDopri5) {
  StudyConfig st = study("nominal");
  st.perturbation.mode = UncertaintyMode::kPlantVariation;
  st.perturbation.errors.l.setConstant(-0.1); // as ClosedLoop.ShortPlantLegs...Singular
  const SimulationResult a = simulate(st);
  const SimulationResult b = simulate(fast(st));
  EXPECT_EQ(a.status, SimStatus::kSingular);
  EXPECT_EQ(b.status, a.status);
  EXPECT_EQ(reason(b.message), reason(a.message)) << a.message << " / " << b.message;
  // Both stop at the same output row: the failure lies between the same two rows.
  EXPECT_EQ(b.t.size(), a.t.size());
}

TEST(FastPath, UnreachableReferenceEndsAtTheSameRowAndBoundary) {
  StudyConfig st = study("nominal");
  st.reference.y_h.end = 0.70; // above l1 + l2: as ClosedLoop.UnreachableReferenceIsReportedNotNaN
  st.controller.alpha_from_epsilon = false;
  const SimulationSetup setup{make_model(st.robot), make_model(st.robot),       st.controller,
                              Vec3::Zero(),         DspReference(st.reference), ImplementationConfig{},
                              SensingStream{}};
  const SimulationResult a = simulate(setup, st.initial, st.integrator);
  const SimulationResult b = simulate(setup, st.initial, fast(st).integrator);
  // The hip is pulled out of the rear leg's reach.  Full extension is one boundary with two
  // sides: the thin band where the knee is straight ([R; J] loses rank: singular) and beyond
  // it the unreachable set.  dopri5's stages jump over the band (unreachable at t = 44.25 ms);
  // a Newton iterate of radau5 lands in it (singular at t = 44.15 ms).  Both name the leg's
  // full extension and stop at the same output row.
  EXPECT_EQ(a.status, SimStatus::kUnreachable);
  EXPECT_TRUE(b.status == SimStatus::kUnreachable || b.status == SimStatus::kSingular) << b.message;
  EXPECT_EQ(b.t.size(), a.t.size());
}

/// The part of a contact_lost message after the force value: the foot and the output time.
std::string foot_and_time(const std::string& message) {
  return message.substr(message.find(" N <= 0"));
}

TEST(FastPath, ContactLossEndsLikeDopri5) {
  // Initial errors of the paper case whose transients lift the front foot: theta_3 off by
  // 0.05 rad (-55.9 N at t = 28 ms) and x_h off by 1 cm, which only just loses the contact
  // (-0.76 N at t = 20 ms): the two integrators must agree on the row and the foot.
  for (const Vec3& p_error : {Vec3(0.0, 0.0, 0.05), Vec3(0.01, 0.0, 0.0)}) {
    SCOPED_TRACE(p_error.transpose());
    StudyConfig st = study("paper");
    st.initial.p_error = p_error;
    const SimulationResult a = simulate(st);
    const SimulationResult b = simulate(fast(st));
    ASSERT_EQ(a.status, SimStatus::kContactLost) << a.message;
    EXPECT_EQ(b.status, a.status) << b.message;
    EXPECT_EQ(foot_and_time(b.message), foot_and_time(a.message)) << a.message << " / " << b.message;
    EXPECT_EQ(b.t.size(), a.t.size());
  }
}

} // namespace
} // namespace bipedmc
