// The fused path of the sampled-data loop (sim/fused_hold.hpp, FusedClosedLoop::fused_point_held)
// against the reference path (ClosedLoop with a held actuator output, BipedRecorder):
// * the hold intervals' derivative to 1e-10 relative on random states, for every effect that
//   acts between the control instants (ideal hold, actuator lag, rate limit, both, joint
//   friction, all), and the output rows to 1e-10 of every series' scale; a state the fast path
//   refuses is one the reference rejects, with the reference's status and message;
// * whole samples for every implementation effect (those of the instants too: torque limit,
//   delay, encoders with the differenced and filtered velocity, noise, a slip, a lost contact):
//   on the reference path's stepper the same steps and the rows to 1e-9, the same status and
//   message; the default pair within the integrator's accuracy; the same bits twice;
// * the law at a measured state (sensing) against the reference controller to 1e-10;
// * the accuracy bar on 200 campaign samples of four 1 kHz / 5 kHz studies against the
//   reference path at 1e-12;
// * the actuators' kinks (the steps land on them) and the choice of the hold's stepper.
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "model/actuation.hpp"
#include "model/kinematics.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/fused_hold.hpp"
#include "sim/fused_recorder.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

#include "fused_loop.hpp"
#include "loop_variants.hpp"
#include "metric_accuracy.hpp"
#include "random_errors.hpp"

namespace bipedmc {
namespace {

/// The paper's case at 1 kHz (it loses contact: good for the right-hand side, whose states are
/// random anyway).
StudyConfig sampled_study() {
  return load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper_1khz.toml");
}

/// The gains tuned for 1 kHz, whose samples end ok: every row of a whole sample compared.
StudyConfig tuned_study() {
  return load_study(std::string(BIPEDMC_SOURCE_DIR) + "/results/implementation_1khz/paper_1khz_tuned.toml");
}

/// The effects that act on the hold intervals' right-hand side.
struct HoldEffect {
  const char* name;
  double lag;    ///< actuator_lag [s]
  double rate;   ///< rate_limit [N m/s]
  bool friction; ///< joint_viscous and joint_coulomb on
};
constexpr HoldEffect kHoldEffects[] = {
    {"ideal_hold", 0.0, 0.0, false},    {"lag", 2e-3, 0.0, false},    {"rate_limit", 0.0, 2e4, false},
    {"lag_and_rate", 2e-3, 2e4, false}, {"friction", 0.0, 0.0, true}, {"everything", 2e-3, 2e4, true},
};

/// A random command change within the last two periods before t (the lag's exponential and the
/// rate limit's ramp both in play), the passive rear ankle at 0 as saturate leaves it.
ActuatorSegment random_segment(const HoldEffect& effect, double t, double h, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), frac(0.0, 1.0);
  ActuatorSegment seg;
  seg.lag = effect.lag;
  seg.rate = effect.rate;
  seg.t0 = t - 2.0 * h * frac(rng);
  for (int i = 1; i < kNumActuators; ++i) {
    seg.command[i] = 80.0 * u(rng);
    seg.start[i] = 80.0 * u(rng);
  }
  return seg;
}

void check_random_states(const HoldEffect& effect, UncertaintyMode mode, std::mt19937_64& rng, int states,
                         int& fused_count, int& refused, double& worst) {
  StudyConfig st = sampled_study();
  st.implementation.actuator_lag = effect.lag;
  st.implementation.rate_limit = effect.rate;
  if (effect.friction) {
    st.implementation.joint_viscous = Vec6::Constant(0.3);
    st.implementation.joint_coulomb = Vec6::Constant(1.5);
  }
  std::optional<SimulationSetup> found = test::feasible_random_setup(st, mode, rng);
  ASSERT_TRUE(found) << "no feasible design in 20 draws";
  const test::FusedLoop built(std::move(*found));
  const ClosedLoop& loop = built.loop;
  const FusedHoldPlant hold(loop);
  const double h = built.setup.implementation.period();
  std::uniform_real_distribution<double> time(0.0, built.setup.reference.duration());
  LoopWorkspace ws;
  for (int n = 0; n < states; ++n) {
    const double t = time(rng);
    const State x = test::random_state_near(built.setup.reference.at(t), rng);
    ActuatorSegment seg = random_segment(effect, t, h, rng);
    ws.hold = &seg;
    State want{}, got{};
    bool reference_failed = false;
    try {
      loop.rhs(x, want, t, ws);
    } catch (const SimulationFailure&) {
      reference_failed = true;
    }
    if (!hold.fused_rhs(x, got, t, seg)) {
      EXPECT_TRUE(reference_failed) << effect.name
                                    << ": the fast path refused a state the reference evaluates";
      ++refused;
      continue;
    }
    ASSERT_FALSE(reference_failed) << effect.name
                                   << ": the fast path evaluated a state the reference rejects";
    ++fused_count;
    for (int offset : {kStateP, kStatePdot}) {
      const double err = test::block_error(got, want, offset);
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-10) << effect.name << ", block " << offset << ", t = " << t;
    }
    // The integral of e is a discrete controller state: (int e)' = 0 exactly on both paths.
    for (int i = 0; i < kNumCoords; ++i) {
      EXPECT_EQ(got[static_cast<size_t>(kStateEint + i)], 0.0);
      EXPECT_EQ(want[static_cast<size_t>(kStateEint + i)], 0.0);
    }
    // rhs (with the fallback) is the fast path's value where it applies.
    State via_rhs{};
    hold.rhs(x, via_rhs, t, ws);
    EXPECT_EQ(via_rhs, got);
  }
}

TEST(FusedHold, EqualsReferenceOnRandomStatesForEveryHoldEffect) {
  std::mt19937_64 rng(33);
  for (const HoldEffect& effect : kHoldEffects) {
    int fused_count = 0, refused = 0;
    double worst = 0.0;
    for (UncertaintyMode mode : {UncertaintyMode::kModelError, UncertaintyMode::kPlantVariation})
      for (int setup = 0; setup < 3; ++setup)
        check_random_states(effect, mode, rng, 150, fused_count, refused, worst);
    EXPECT_GT(fused_count, 800) << effect.name;
    RecordProperty(std::string("worst_") + effect.name, test::scientific(worst));
  }
}

/// The output rows under sampled-data control: FusedRecorder with the loop's hold
/// (FusedClosedLoop::fused_point_held) against BipedRecorder (ClosedLoop::evaluate with the
/// hold) on random states, for every hold effect, every series to 1e-10 of its scale.
TEST(FusedHold, RowsEqualReferenceRowsOnRandomStatesForEveryHoldEffect) {
  std::mt19937_64 rng(3333);
  int compared = 0;
  double worst = 0.0;
  for (const HoldEffect& effect : kHoldEffects) {
    StudyConfig st = sampled_study();
    st.implementation.actuator_lag = effect.lag;
    st.implementation.rate_limit = effect.rate;
    if (effect.friction) {
      st.implementation.joint_viscous = Vec6::Constant(0.3);
      st.implementation.joint_coulomb = Vec6::Constant(1.5);
    }
    std::optional<SimulationSetup> found = test::feasible_random_setup(st, UncertaintyMode::kModelError, rng);
    ASSERT_TRUE(found);
    const test::FusedLoop built(std::move(*found));
    const double h = built.setup.implementation.period();
    std::uniform_real_distribution<double> time(0.0, built.setup.reference.duration());
    for (int n = 0; n < 100; ++n) {
      const double t = time(rng);
      const State x = test::random_state_near(built.setup.reference.at(t), rng);
      ActuatorSegment seg = random_segment(effect, t, h, rng);
      LoopWorkspace ws;
      ws.hold = &seg;
      SimulationResult want, got;
      BipedRecorder reference(built.loop, ws, want, 1);
      BipedRecorder store(built.loop, ws, got, 1);
      FusedRecorder fused(built.fused, store, &ws);
      bool reference_failed = false;
      try {
        reference(x, t, 0);
      } catch (const SimulationFailure&) {
        reference_failed = true;
      }
      RowValues v;
      if (!fused.fused_row(x, t, v)) {
        EXPECT_TRUE(reference_failed) << effect.name;
        continue;
      }
      if (reference_failed) continue; // e.g. a row the reference finds non-finite: not compared
      fused(x, t, 0);
      ++compared;
      for (const auto& [what, a, b] :
           {std::tuple<const char*, const Series*, const Series*>{"theta", &got.theta, &want.theta},
            {"theta_dot", &got.theta_dot, &want.theta_dot},
            {"theta_ddot", &got.theta_ddot, &want.theta_ddot},
            {"T", &got.T, &want.T},
            {"tau", &got.tau, &want.tau},
            {"e", &got.e, &want.e},
            {"s", &got.s, &want.s},
            {"grf_rear", &got.grf_rear, &want.grf_rear},
            {"grf_front", &got.grf_front, &want.grf_front},
            {"switching_gain", &got.switching_gain, &want.switching_gain},
            {"K_diag", &got.K_diag, &want.K_diag}}) {
        const double scale = std::max(b->cwiseAbs().maxCoeff(), 1e-6);
        const double err = (*a - *b).cwiseAbs().maxCoeff() / scale;
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-10) << effect.name << ", " << what << ", t = " << t;
      }
      // Delta_D vanishes with an exact model: measured against the torque it is made of.
      const double torque = std::max(want.T.cwiseAbs().maxCoeff(), 1.0);
      EXPECT_LT((got.delta_D - want.delta_D).cwiseAbs().maxCoeff() / torque, 1e-10) << effect.name;
    }
  }
  EXPECT_GT(compared, 400);
  RecordProperty("worst", test::scientific(worst));
}

/// The law at a measured state (sensing, src/sim/implementation.md): FusedClosedLoop::fused_law_at
/// against SlidingModeController::compute of the same ControllerInput, on random states with
/// measured angles and rates off the true ones, for every torque distribution and both
/// switching laws: the torque to 1e-10 of its scale.
TEST(FusedHold, MeasuredLawEqualsTheReferenceControllerOnRandomStates) {
  std::mt19937_64 rng(333);
  int compared = 0;
  double worst = 0.0;
  for (const auto& [name, distribution] : kTorqueDistributionChoices) {
    for (Switching switching : {Switching::kTanh, Switching::kSign}) {
      StudyConfig st = tuned_study();
      st.controller.distribution = distribution;
      st.controller.switching = switching;
      std::optional<SimulationSetup> found =
          test::feasible_random_setup(st, UncertaintyMode::kModelError, rng);
      ASSERT_TRUE(found) << name;
      const test::FusedLoop built(std::move(*found));
      std::uniform_real_distribution<double> time(0.0, built.setup.reference.duration()), u(-1.0, 1.0);
      LoopWorkspace ws;
      ControllerWorkspace cws;
      for (int n = 0; n < 60; ++n) {
        const double t = time(rng);
        const State x = test::random_state_near(built.setup.reference.at(t), rng);
        try {
          built.loop.control(x, t, ws); // the true configuration
        } catch (const SimulationFailure&) {
          continue;
        }
        ControllerInput in;
        for (int i = 0; i < kNumLinks; ++i) {
          in.theta[i] = ws.snap.theta[i] + 1e-4 * u(rng);
          in.theta_dot[i] = ws.snap.theta_dot[i] + 1e-2 * u(rng);
        }
        in.p = task_coordinates(built.setup.plant.params, in.theta);
        in.p_dot = task_jacobian(built.setup.plant.params, in.theta) * in.theta_dot;
        in.e_int = Vec3(x[kStateEint], x[kStateEint + 1], x[kStateEint + 2]);
        in.ref = built.setup.reference.at(t);
        ControllerOutput want;
        built.controller.compute(in, cws, want);
        FusedPoint pt;
        if (!built.fused.fused_law_at(in.theta, in.theta_dot, in.p, in.p_dot, in.e_int, t, pt)) {
          EXPECT_FALSE(want.T.allFinite())
              << name << ": the fused law refused a state the reference evaluates";
          continue;
        }
        ++compared;
        const double err =
            (pt.T - want.T).cwiseAbs().maxCoeff() / std::max(want.T.cwiseAbs().maxCoeff(), 1.0);
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-10) << name << ", t = " << t;
        EXPECT_LT((pt.s - want.s).cwiseAbs().maxCoeff(), 1e-12) << name;
      }
    }
  }
  EXPECT_GT(compared, 250);
  RecordProperty("worst", test::scientific(worst));
}

TEST(FusedHold, ARefusedStateEndsWithTheReferenceStatusAndMessage) {
  const StudyConfig st = sampled_study();
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  const FusedHoldPlant hold(built.loop);
  ActuatorSegment seg;
  LoopWorkspace ws;
  ws.hold = &seg;
  const double t = 0.05;
  State far = test::on_reference(built.setup.reference.at(t));
  far[kStateP + 1] = 2.0; // the hip 2 m high: out of reach
  State nan = test::on_reference(built.setup.reference.at(t));
  nan[kStatePdot] = std::nan("");
  for (const State& x : {far, nan}) {
    State dxdt{};
    EXPECT_FALSE(hold.fused_rhs(x, dxdt, t, seg));
    std::string want_message, got_message;
    SimStatus want_status = SimStatus::kOk, got_status = SimStatus::kOk;
    try {
      built.loop.rhs(x, dxdt, t, ws);
    } catch (const SimulationFailure& f) {
      want_status = f.status();
      want_message = f.what();
    }
    try {
      hold.rhs(x, dxdt, t, ws);
    } catch (const SimulationFailure& f) {
      got_status = f.status();
      got_message = f.what();
    }
    EXPECT_NE(want_status, SimStatus::kOk);
    EXPECT_EQ(got_status, want_status);
    EXPECT_EQ(got_message, want_message);
  }
}

/// The implementation effects of a whole sample (those of the control instants included).
struct SampleEffect {
  const char* name;
  void (*apply)(ImplementationConfig&);
  bool kink = false; ///< the right-hand side has a kink inside an interval (the rate limit's ramp end)
  SimStatus status = SimStatus::kOk; ///< the sample's status (on both paths)
};
const SampleEffect kSampleEffects[] = {
    {"zoh", [](ImplementationConfig&) {}},
    {"lag", [](ImplementationConfig& c) { c.actuator_lag = 3e-4; }},
    {"rate_limit", [](ImplementationConfig& c) { c.rate_limit = 3e4; }, true},
    {"torque_limit", [](ImplementationConfig& c) { c.torque_limit << 0, 60, 60, 60, 60, 60; }},
    {"friction",
     [](ImplementationConfig& c) {
       c.joint_viscous = Vec6::Constant(0.2);
       c.joint_coulomb = Vec6::Constant(1.0);
     }},
    {"delay", [](ImplementationConfig& c) { c.delay = 0.5; }},
    {"encoder_difference_filter",
     [](ImplementationConfig& c) {
       c.encoder_counts = Vec5::Constant(1 << 20);
       c.velocity = SensedVelocity::kDifference;
       c.velocity_filter = 5e-4; // at 1 kHz the differenced velocity loses the contact at 8 ms
     },
     false, SimStatus::kContactLost},
    {"noise",
     [](ImplementationConfig& c) {
       c.noise_theta = Vec5::Constant(1e-6);
       c.noise_theta_dot = Vec5::Constant(1e-4);
     }},
    {"slip", [](ImplementationConfig& c) { c.ground_mu = 0.2; }, false, SimStatus::kSlip},
};

/// max over rows and columns of |a - b| / max(max |b|, floor).
double series_error(const Series& a, const Series& b, double floor) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return INFINITY;
  if (b.size() == 0) return 0.0;
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

TEST(FusedHold, SampleEqualsTheReferencePathForEveryImplementationEffect) {
  for (const SampleEffect& effect : kSampleEffects) {
    StudyConfig st = tuned_study();
    effect.apply(st.implementation);
    st.integrator.stepper = "cash_karp";
    st.integrator.rhs = "reference";
    // The reference path at 1e-10, at 1e-12 where it steps over kinks (see below).
    st.integrator.abs_tol = st.integrator.rel_tol = effect.kink ? 1e-12 : 1e-10;
    const SimulationResult want = simulate(st, SensingStream{20261213, 3});
    st.integrator.abs_tol = st.integrator.rel_tol = 1e-10;
    st.integrator.rhs = "fused";
    const SimulationResult got = simulate(st, SensingStream{20261213, 3});
    ASSERT_EQ(got.status, want.status) << effect.name << ": " << got.message;
    ASSERT_EQ(got.t.size(), want.t.size()) << effect.name;
    EXPECT_EQ(want.status, effect.status) << effect.name << ": " << want.message;
    EXPECT_EQ(got.message, want.message) << effect.name; // a slip: the same row, foot and ratio
    // Where the right-hand side is smooth on every step the two paths take the same steps and
    // differ by rounding; under the rate limit the fused path lands its steps on the ramps' ends
    // (ActuatorSegment::next_kink) and the reference path steps over them (its error at 1e-10:
    // 2e-7 of T), so there the fused path at 1e-10 is compared with the reference path at 1e-12,
    // to 1e-7.
    const double bound = effect.kink ? 1e-7 : 1e-9;
    if (!effect.kink) {
      EXPECT_EQ(got.steps, want.steps) << effect.name;
    }
    for (const auto& [what, a, b, floor] :
         {std::tuple<const char*, const Series*, const Series*, double>{"p", &got.p, &want.p, 1.0},
          {"p_dot", &got.p_dot, &want.p_dot, 1.0},
          {"theta", &got.theta, &want.theta, 1.0},
          {"T", &got.T, &want.T, 1.0},
          {"e", &got.e, &want.e, 1e-6},
          {"grf_front", &got.grf_front, &want.grf_front, 1.0}}) {
      EXPECT_LT(series_error(*a, *b, floor), bound) << effect.name << ", " << what;
    }
    // The default pair of the fused path (sampled_stepper: dopri5 with the lag and the rate
    // limit) and dopri5 everywhere, at the same tolerance: within the integrator's accuracy of the
    // reference path, the same status.
    for (const char* stepper : {"radau5", "dopri5"}) {
      st.integrator.stepper = stepper;
      const SimulationResult def = simulate(st, SensingStream{20261213, 3});
      ASSERT_EQ(def.status, want.status) << effect.name << ", " << stepper << ": " << def.message;
      EXPECT_LT(series_error(def.p, want.p, 1.0), 1e-7) << effect.name << ", " << stepper;
      EXPECT_LT(series_error(def.T, want.T, 1.0), 1e-5) << effect.name << ", " << stepper;
      // Twice the same run: the same bits.
      const SimulationResult again = simulate(st, SensingStream{20261213, 3});
      EXPECT_TRUE(again.p == def.p && again.T == def.T && again.steps == def.steps) << effect.name;
    }
  }
}

/// The accuracy bar on campaign samples: 200 samples of the study's own campaign (its
/// design and seed), the fused path with the default hold stepper at the study's tolerance
/// (1e-7) against the reference path at 1e-12: every headline metric within 1e-4 (relative,
/// with the absolute floors of tests/metric_accuracy.hpp), the same status, the same failure
/// time (a slip's or a lost contact's row).
TEST(FusedHold, CampaignSamplesMeetTheBarAgainstTheReferencePathAt1e12) {
  struct Variant {
    const char* name;
    void (*apply)(ImplementationConfig&);
  };
  const Variant variants[] = {
      {"1khz", [](ImplementationConfig&) {}},
      {"5khz", [](ImplementationConfig& c) { c.control_rate = 5000.0; }},
      {"1khz_sensing_torque_limit",
       [](ImplementationConfig& c) {
         c.encoder_counts = Vec5::Constant(1 << 20);
         c.velocity = SensedVelocity::kDifference;
         c.torque_limit << 0, 120, 120, 120, 120, 120;
       }},
      {"1khz_lag_slip",
       [](ImplementationConfig& c) {
         c.actuator_lag = 3e-4;
         c.ground_mu = 0.3;
       }},
  };
  for (const Variant& variant : variants) {
    StudyConfig fast = tuned_study();
    variant.apply(fast.implementation);
    fast.integrator.rhs = "fused";
    fast.integrator.stepper = IntegratorConfig{}.stepper; // the hold's default pair
    StudyConfig ref = fast;
    ref.integrator.rhs = "reference";
    ref.integrator.abs_tol = ref.integrator.rel_tol = 1e-12;
    const long n = 200;
    const Sampler sampler(fast.campaign.design, fast.uncertainty, std::max(n, fast.campaign.samples),
                          fast.campaign.seed);
    WorstError bar, all;
    long failures = 0;
    for (long i = 0; i < n; ++i) {
      const auto v = sampler.sample(i);
      const SensingStream stream{fast.campaign.seed, static_cast<std::uint64_t>(i)};
      std::string message;
      const SampleMetrics a = evaluate_sample(fast, fast.uncertainty, v, message, nullptr, stream);
      const SampleMetrics b = evaluate_sample(ref, ref.uncertainty, v, message, nullptr, stream);
      ASSERT_EQ(a.status, b.status) << variant.name << ", sample " << i;
      if (b.status != SimStatus::kOk) ++failures;
      // The time of a slip or a lost contact: the same output row (NaN for an ok sample).
      if (b.status != SimStatus::kOk) {
        EXPECT_EQ(a.at(kFailureTime), b.at(kFailureTime)) << variant.name << ", sample " << i;
      }
      metric_errors(a, b, "", bar, all);
    }
    EXPECT_LT(bar.value, 1e-4) << variant.name << ": " << bar.which;
    RecordProperty(std::string("worst_") + variant.name, test::scientific(bar.value) + " " + bar.which);
    RecordProperty(std::string("failures_") + variant.name, static_cast<int>(failures));
  }
}

TEST(FusedHold, ActuatorKinkIsWhereTheRampEnds) {
  ActuatorSegment seg;
  seg.t0 = 0.01;
  seg.start << 0, 10, 0, -5, 0, 0;
  seg.command << 0, 40, 0, -25, 1, 0;
  // A pure rate limit (r = 1e4 N m/s): each ramp ends where its command is reached,
  // t0 + |c - y0| / r: 3 ms, 2 ms, 0.1 ms after t0.
  seg.rate = 1e4;
  EXPECT_DOUBLE_EQ(seg.next_kink(0.0, 1e-12), 0.01 + 1e-4);
  EXPECT_DOUBLE_EQ(seg.next_kink(0.01 + 1e-4, 1e-12), 0.01 + 2e-3);
  EXPECT_DOUBLE_EQ(seg.next_kink(0.01 + 2e-3, 1e-12), 0.01 + 3e-3);
  EXPECT_EQ(seg.next_kink(0.01 + 3e-3, 1e-12), INFINITY);
  const Vec6 at = seg.output(0.01 + 2e-3), before = seg.output(0.01 + 2e-3 - 1e-6);
  EXPECT_EQ(at[3], -25.0);     // reached
  EXPECT_NE(before[3], -25.0); // still ramping
  // With a lag T = 1 ms the ramp ends where |c - tau| = r T = 10 N m: (30 - 10) / r = 2 ms and
  // (20 - 10) / r = 1 ms after t0; the third gap (1 N m) is lag from the start (no kink).
  seg.lag = 1e-3;
  EXPECT_DOUBLE_EQ(seg.next_kink(0.0, 1e-12), 0.01 + 1e-3);
  EXPECT_DOUBLE_EQ(seg.next_kink(0.01 + 1e-3, 1e-12), 0.01 + 2e-3);
  EXPECT_NEAR(std::abs(seg.command[1] - seg.output(0.01 + 2e-3)[1]), 10.0, 1e-12);
  // A pure lag or an ideal actuator: smooth from the command change on.
  seg.rate = 0.0;
  EXPECT_EQ(seg.next_kink(0.0, 1e-12), INFINITY);
}

TEST(FusedHold, SampledStepperIsTheStudysExplicitPairOrTheDefault) {
  ImplementationConfig ideal, lag, rate;
  ideal.control_rate = lag.control_rate = rate.control_rate = 1000.0;
  lag.actuator_lag = 1e-3;
  rate.rate_limit = 1e4;
  IntegratorConfig c;
  c.rhs = "reference";
  for (const char* s : {"dopri5", "fehlberg78", "radau5", "rk4"}) {
    c.stepper = s;
    EXPECT_EQ(sampled_stepper(c, ideal), ode::Stepper::kCashKarp) << s; // the path before issue #33
    EXPECT_EQ(sampled_stepper(c, lag), ode::Stepper::kCashKarp) << s;
  }
  c.rhs = "fused";
  c.stepper = "cash_karp";
  EXPECT_EQ(sampled_stepper(c, lag), ode::Stepper::kCashKarp);
  c.stepper = "dopri5";
  EXPECT_EQ(sampled_stepper(c, ideal), ode::Stepper::kDopri5);
  c.stepper = "fehlberg78";
  EXPECT_EQ(sampled_stepper(c, ideal), ode::Stepper::kFehlberg78);
  // The default (results/sampled_stepper/README.md).
  for (const char* s : {"radau5", "rosenbrock4", "rk4"}) {
    c.stepper = s;
    EXPECT_EQ(sampled_stepper(c, ideal), ode::Stepper::kCashKarp) << s;
    EXPECT_EQ(sampled_stepper(c, lag), ode::Stepper::kDopri5) << s;
    EXPECT_EQ(sampled_stepper(c, rate), ode::Stepper::kDopri5) << s;
  }
}

} // namespace
} // namespace bipedmc
