// The fused right-hand side (sim/fused_closed_loop.hpp) against the reference ClosedLoop::rhs:
// the same derivative to 1e-10 relative on random states for every torque distribution, both
// switching laws and both perturbation modes; a whole simulate with integrator.rhs = "fused"
// gives the reference's metrics and status; every failure keeps the reference's status and
// message.
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "campaign/sample_metrics.hpp"
#include "control/lyapunov_design.hpp"
#include "io/study_file.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/simulate.hpp"

#include "fused_loop.hpp"
#include "fused_sample_check.hpp"
#include "loop_variants.hpp"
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

struct Counts {
  int fused = 0;      ///< states the fast path evaluated
  int refused = 0;    ///< states it left to the reference, which then threw
  double worst = 0.0; ///< largest block error seen
};

/// `states` random states near the reference of one random setup; every state the fast path
/// takes agrees with the reference to 1e-10 per block; every state it refuses the reference
/// reports as a failure.
void check_random_states(const StudyConfig& base, TorqueDistribution distribution, Switching switching,
                         UncertaintyMode mode, std::mt19937_64& rng, int states, Counts& counts) {
  StudyConfig st = base;
  st.controller.distribution = distribution;
  st.controller.switching = switching;
  std::optional<SimulationSetup> found = test::feasible_random_setup(st, mode, rng);
  ASSERT_TRUE(found) << "no feasible design in 20 draws";
  const test::FusedLoop built(std::move(*found));
  const SimulationSetup& setup = built.setup;
  const ClosedLoop& loop = built.loop;
  const FusedClosedLoop& fused = built.fused;
  ASSERT_TRUE(FusedClosedLoop::covers(loop));
  LoopWorkspace ws;
  std::uniform_real_distribution<double> time(0.0, setup.reference.duration());
  for (int n = 0; n < states; ++n) {
    const double t = time(rng);
    const State x = test::random_state_near(setup.reference.at(t), rng);
    State want{}, got{};
    bool reference_failed = false;
    try {
      loop.rhs(x, want, t, ws);
    } catch (const SimulationFailure&) {
      reference_failed = true;
    }
    if (!fused.fused_rhs(x, got, t)) {
      EXPECT_TRUE(reference_failed) << "the fast path refused a state the reference evaluates, t = " << t;
      ++counts.refused;
      continue;
    }
    ASSERT_FALSE(reference_failed) << "the fast path evaluated a state the reference rejects, t = " << t;
    ++counts.fused;
    for (int block : {kStateP, kStatePdot, kStateEint}) {
      const double err = test::block_error(got, want, block);
      counts.worst = std::max(counts.worst, err);
      EXPECT_LE(err, 1e-10) << to_string(distribution) << " " << to_string(switching) << " "
                            << to_string(mode) << " block " << block << " t = " << t;
    }
    // The tracking structure radau5 solves its stage systems with (FusedBatchSystem::
    // kTrackingBlock, src/sim/radau5_stage_solver.hpp): p' = ṗ and (∫e)' = p - p_d(t), exactly.
    const ReferencePoint ref = setup.reference.at(t);
    for (int i = 0; i < kNumCoords; ++i) {
      EXPECT_EQ(got[kStateP + i], x[kStatePdot + i]);
      EXPECT_EQ(got[kStateEint + i], x[kStateP + i] - ref.p[i]);
    }
    // rhs() is fused_rhs() where the fast path applies: the same numbers, bit for bit.
    State via_rhs{};
    fused.rhs(x, via_rhs, t, ws);
    EXPECT_EQ(via_rhs, got);
  }
}

TEST(FusedClosedLoop, EqualsReferenceOnRandomStatesForEveryDistributionAndSwitching) {
  const StudyConfig base = study("paper");
  std::mt19937_64 rng(20261215);
  test::for_each_loop_variant([&](const std::string& name, TorqueDistribution distribution,
                                  Switching switching, UncertaintyMode mode) {
    Counts counts;
    for (int sample = 0; sample < 4; ++sample)
      check_random_states(base, distribution, switching, mode, rng, 250, counts);
    // The test is not empty: nearly every state takes the fast path.
    EXPECT_GT(counts.fused, 950) << name;
    RecordProperty(name + "_" + to_string(switching) + "_" + to_string(mode) + "_worst",
                   test::scientific(counts.worst));
  });
}

/// A whole sample (tests/fused_sample_check.hpp), its worst metric recorded.
void expect_same_metrics(const StudyConfig& st) {
  int compared = 0;
  test::WorstMetric worst;
  test::expect_fused_sample_as_reference(st, compared, worst);
  EXPECT_GT(compared, 20);
  ::testing::Test::RecordProperty(st.name + "_" + to_string(st.perturbation.mode) + "_worst_metric",
                                  test::scientific(worst.relative) + " " + worst.name);
}

TEST(FusedClosedLoop, WholeSimulationGivesTheReferenceMetrics) {
  for (const char* name : {"nominal", "paper", "paper_friction_optimal", "paper_min_actuator_torque"}) {
    SCOPED_TRACE(name);
    expect_same_metrics(study(name));
  }
  StudyConfig variation = study("paper");
  variation.perturbation.mode = UncertaintyMode::kPlantVariation;
  SCOPED_TRACE("paper, plant_variation");
  expect_same_metrics(variation);
}

TEST(FusedClosedLoop, UnreachableStateFallsBackToTheReferenceStatus) {
  const StudyConfig st = study("paper");
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  const FusedClosedLoop& fused = built.fused;
  LoopWorkspace ws;
  State x{}, dxdt{};
  x[kStateP + kHipX] = 0.31;
  x[kStateP + kHipY] = 0.70; // above l1 + l2 = 0.634 m
  EXPECT_FALSE(fused.fused_rhs(x, dxdt, 0.0));
  try {
    fused.rhs(x, dxdt, 0.0, ws);
    ADD_FAILURE() << "no failure";
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.status(), SimStatus::kUnreachable) << f.what();
  }
  x[kStateP + kHipY] = 0.42;
  x[kStatePdot + kHipX] = std::nan("");
  try {
    fused.rhs(x, dxdt, 0.0, ws);
    ADD_FAILURE() << "no failure";
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.status(), SimStatus::kNumerical) << f.what();
    EXPECT_NE(std::string(f.what()).find("x_h_dot"), std::string::npos) << f.what();
  }
}

TEST(FusedClosedLoop, UnreachableReferenceGivesTheReferenceStatusAndMessage) {
  StudyConfig st = study("nominal");
  st.reference.y_h.end = 0.70; // as ClosedLoop.UnreachableReferenceIsReportedNotNaN
  st.controller.alpha_from_epsilon = false;
  const SimulationSetup setup{make_model(st.robot), make_model(st.robot),       st.controller,
                              Vec3::Zero(),         DspReference(st.reference), ImplementationConfig{},
                              SensingStream{}};
  IntegratorConfig reference = st.integrator, fused = st.integrator;
  fused.rhs = "fused";
  const SimulationResult a = simulate(setup, st.initial, reference);
  const SimulationResult b = simulate(setup, st.initial, fused);
  EXPECT_EQ(a.status, SimStatus::kUnreachable);
  EXPECT_EQ(b.status, a.status);
  EXPECT_EQ(b.message, a.message);
  EXPECT_EQ(b.t.size(), a.t.size());
}

TEST(FusedClosedLoop, StraightKneeGivesTheReferenceStatusAndMessage) {
  StudyConfig st = study("nominal");
  st.perturbation.mode = UncertaintyMode::kPlantVariation;
  st.perturbation.errors.l.setConstant(-0.1); // as ClosedLoop.ShortPlantLegs...Singular
  st.integrator.rhs = "reference";
  const SimulationResult a = simulate(st);
  st.integrator.rhs = "fused";
  const SimulationResult b = simulate(st);
  EXPECT_EQ(a.status, SimStatus::kSingular);
  EXPECT_EQ(b.status, a.status);
  EXPECT_EQ(b.message, a.message);
  EXPECT_EQ(b.t.size(), a.t.size());
}

TEST(FusedClosedLoop, ImplementationEffectsOnTheRhsUseTheReference) {
  const StudyConfig st = study("paper");
  SimulationSetup setup = make_setup(st, st.perturbation.mode, st.perturbation.errors);
  setup.implementation.torque_limit.setConstant(30.0);
  // The loop is built here, not by test::FusedLoop: the test changes the setup's settings after.
  const SlidingModeController controller(setup.estimate, setup.controller);
  const ClosedLoop loop(setup.plant, controller, setup.reference, &setup.implementation);
  EXPECT_FALSE(FusedClosedLoop::covers(loop));
  const FusedClosedLoop fused(loop);
  const State x = test::on_reference(setup.reference.at(0.03), 1e-3);
  LoopWorkspace ws;
  State a{}, b{};
  EXPECT_FALSE(fused.fused_rhs(x, b, 0.03));
  loop.rhs(x, a, 0.03, ws);
  fused.rhs(x, b, 0.03, ws);
  EXPECT_EQ(a, b);
  // ground_mu acts on the output rows only: the fast path still applies.
  setup.implementation.torque_limit.setZero();
  setup.implementation.ground_mu = 0.5;
  EXPECT_TRUE(FusedClosedLoop::covers(loop));
}

} // namespace
} // namespace bipedmc
