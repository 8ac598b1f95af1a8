// The batched fused right-hand side (FusedClosedLoop::fused_rhs_batch, rhs_batch) against the
// scalar fused_rhs and rhs: on random states of random setups, for every torque distribution
// and both switching laws, with 1-4 lanes and accepted and rejected states mixed, every lane
// is the scalar value bit for bit and rejected where the scalar rejects; rhs_batch throws the
// failure of the lowest failing lane; a whole default-integrator sample (radau5 with the
// batches) is the same sample, bit for bit, as without them.  In a BIPEDMC_ISA = x86-64-v3
// build (__AVX__) the lanes (four in one register for three or four states) are not contracted
// and the scalar code is: there a lane equals the scalar value to rounding (kScalarTolerance)
// and, bit for bit, the same state evaluated alone (a pair of lanes); the sample test does not
// apply (fused_closed_loop.md, section 6).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "sim/fast_path_switches.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/simulate.hpp"

#include "fused_loop.hpp"
#include "metric_accuracy.hpp"
#include "random_errors.hpp"

namespace bipedmc {
namespace {

StudyConfig study(const std::string& name) {
  return load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml");
}

bool same_bits(const State& a, const State& b) {
  return std::memcmp(a.data(), b.data(), sizeof(State)) == 0;
}

#if defined(__AVX__)
constexpr bool kLanesAreScalarBits = false;
#else
constexpr bool kLanesAreScalarBits = true;
#endif
/// x86-64-v3: |lane - scalar| <= kScalarTolerance (1 + max |scalar|) component-wise.
constexpr double kScalarTolerance = 1e-11;

/// A lane and the scalar value: bit for bit, or (x86-64-v3) to rounding.
::testing::AssertionResult lane_matches_scalar(const State& lane, const State& scalar) {
  if (kLanesAreScalarBits) {
    if (same_bits(lane, scalar)) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "not the scalar bits";
  }
  double scale = 1.0;
  for (double v : scalar)
    scale = std::max(scale, std::abs(v));
  for (size_t c = 0; c < lane.size(); ++c)
    if (!(std::abs(lane[c] - scalar[c]) <= kScalarTolerance * scale))
      return ::testing::AssertionFailure()
             << "component " << c << ": " << lane[c] << " against " << scalar[c];
  return ::testing::AssertionSuccess();
}

/// A state the fast path rejects, of one of four kinds: out of reach, a NaN, an infinity, a
/// straight rear knee (hip at l1 + l2 times (1 - 1e-6) from the rear foot).
State rejected_state(const State& near, int kind, const BipedModel& plant) {
  State x = near;
  switch (kind) {
  case 0: x[kStateP + kHipY] = 0.70; break; // above l1 + l2
  case 1: x[kStatePdot + kHipX] = std::numeric_limits<double>::quiet_NaN(); break;
  case 2: x[kStateEint + kTrunk] = std::numeric_limits<double>::infinity(); break;
  default: {
    const double reach = (plant.params.l[0] + plant.params.l[1]) * (1.0 - 1e-6);
    const double r = std::hypot(x[kStateP + kHipX], x[kStateP + kHipY]);
    x[kStateP + kHipX] *= reach / r;
    x[kStateP + kHipY] *= reach / r;
  }
  }
  return x;
}

struct Counts {
  long accepted = 0; ///< lanes the fast path took
  long rejected = 0; ///< lanes it left to the reference
  long batches = 0;
};

void check_batches(const StudyConfig& base, TorqueDistribution distribution, Switching switching,
                   std::mt19937_64& rng, int batches, Counts& counts) {
  StudyConfig st = base;
  st.controller.distribution = distribution;
  st.controller.switching = switching;
  std::optional<SimulationSetup> found = test::feasible_random_setup(st, st.perturbation.mode, rng);
  ASSERT_TRUE(found) << "no feasible design in 20 draws";
  const test::FusedLoop built(std::move(*found));
  const SimulationSetup& setup = built.setup;
  const FusedClosedLoop& fused = built.fused;
  ASSERT_TRUE(FusedClosedLoop::covers(built.loop));
  LoopWorkspace ws;
  std::uniform_real_distribution<double> time(0.0, setup.reference.duration()), unit(0.0, 1.0);
  std::uniform_int_distribution<int> lanes(1, FusedClosedLoop::kBatchLanes), kind(0, 3);
  for (int b = 0; b < batches; ++b) {
    const int n = lanes(rng);
    State x[FusedClosedLoop::kBatchLanes], got[FusedClosedLoop::kBatchLanes],
        want[FusedClosedLoop::kBatchLanes];
    double t[FusedClosedLoop::kBatchLanes];
    for (int i = 0; i < n; ++i) {
      t[i] = time(rng);
      x[i] = test::random_state_near(setup.reference.at(t[i]), rng);
      if (unit(rng) < 0.2) x[i] = rejected_state(x[i], kind(rng), setup.plant);
      got[i].fill(-1.0);
    }
    const unsigned mask = fused.fused_rhs_batch(x, got, t, n);
    EXPECT_EQ(mask >> n, 0u);
    ++counts.batches;
    for (int i = 0; i < n; ++i) {
      const bool accepted = fused.fused_rhs(x[i], want[i], t[i]);
      ASSERT_EQ(accepted, (mask >> i & 1u) != 0u) << "lane " << i << " of " << n << ", t = " << t[i];
      // The same state alone (the first lane of a pair): the same acceptance and bits.
      State alone;
      ASSERT_EQ(fused.fused_rhs_batch(&x[i], &alone, &t[i], 1), mask >> i & 1u)
          << "lane " << i << " of " << n;
      if (accepted) {
        ++counts.accepted;
        EXPECT_TRUE(same_bits(got[i], alone)) << "lane " << i << " of " << n << " alone, t = " << t[i];
        EXPECT_TRUE(lane_matches_scalar(got[i], want[i])) << "lane " << i << " of " << n << ", t = " << t[i];
      } else {
        ++counts.rejected;
      }
    }
    // rhs_batch: rhs lane by lane, the same values and the same first failure.
    State a[FusedClosedLoop::kBatchLanes], r[FusedClosedLoop::kBatchLanes];
    std::string scalar_failure, batch_failure;
    int scalar_calls = 0, attempted = 0;
    try {
      for (int i = 0; i < n; ++i) {
        ++scalar_calls;
        fused.rhs(x[i], a[i], t[i], ws);
      }
    } catch (const SimulationFailure& f) {
      scalar_failure = std::to_string(static_cast<int>(f.status())) + " " + f.what();
    }
    try {
      fused.rhs_batch(x, r, t, n, ws, &attempted);
    } catch (const SimulationFailure& f) {
      batch_failure = std::to_string(static_cast<int>(f.status())) + " " + f.what();
    }
    EXPECT_EQ(batch_failure, scalar_failure);
    EXPECT_EQ(attempted, scalar_calls);
    for (int i = 0; i < scalar_calls - (scalar_failure.empty() ? 0 : 1); ++i)
      EXPECT_TRUE(lane_matches_scalar(r[i], a[i])) << "rhs_batch lane " << i << " of " << n;
  }
}

TEST(FusedBatch, EveryLaneIsTheScalarFusedRhsBitForBit) {
  const StudyConfig base = study("paper");
  std::mt19937_64 rng(20261223);
  for (const auto& [name, distribution] : kTorqueDistributionChoices) {
    for (Switching switching : {Switching::kTanh, Switching::kSign}) {
      SCOPED_TRACE(std::string(name) + " " + to_string(switching));
      Counts counts;
      for (int sample = 0; sample < 3; ++sample)
        check_batches(base, distribution, switching, rng, 300, counts);
      // Not empty: both kinds of lanes, every batch width.
      EXPECT_GT(counts.accepted, 1000) << name;
      EXPECT_GT(counts.rejected, 100) << name;
      RecordProperty(std::string(name) + "_" + to_string(switching) + "_lanes",
                     std::to_string(counts.accepted) + " accepted, " + std::to_string(counts.rejected) +
                         " rejected");
    }
  }
}

TEST(FusedBatch, RhsBatchThrowsTheLowestFailingLane) {
  const StudyConfig st = study("paper");
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  const SimulationSetup& setup = built.setup;
  const FusedClosedLoop& fused = built.fused;
  const State ok = test::on_reference(setup.reference.at(0.1));
  // Lane 1 unreachable, lane 2 NaN: the unreachable failure, after two calls.
  const State x[4] = {ok, rejected_state(ok, 0, setup.plant), rejected_state(ok, 1, setup.plant), ok};
  const double t[4] = {0.1, 0.1, 0.1, 0.1};
  State d[4];
  LoopWorkspace ws;
  int attempted = 0;
  try {
    fused.rhs_batch(x, d, t, 4, ws, &attempted);
    ADD_FAILURE() << "no failure";
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.status(), SimStatus::kUnreachable) << f.what();
  }
  EXPECT_EQ(attempted, 2);
  EXPECT_EQ(fused.fused_rhs_batch(x, d, t, 4), 0b1001u);
}

/// simulate with and without the batches: the same result, bit for bit (wall time aside).
void expect_same_sample(const StudyConfig& st) {
  set_fused_batching(false);
  const SimulationResult a = simulate(st);
  set_fused_batching(true);
  const SimulationResult b = simulate(st);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);
  ASSERT_EQ(a.t.size(), b.t.size());
  if (a.status == SimStatus::kOk) {
    EXPECT_GT(a.t.size(), 10);
  }
  const auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), sizeof(double) * x.size()) == 0;
  };
  EXPECT_TRUE(same(a.t, b.t));
  EXPECT_TRUE(same(a.p, b.p));
  EXPECT_TRUE(same(a.p_dot, b.p_dot));
  EXPECT_TRUE(same(a.e, b.e));
  EXPECT_TRUE(same(a.T, b.T));
  EXPECT_TRUE(same(a.grf_front, b.grf_front));
  SampleMetrics ma, mb;
  compute_metrics(a, ma);
  compute_metrics(b, mb);
  for (int m = 0; m < kNumMetrics; ++m) {
    if (m == kWallTime) continue;
    for (int c = 0; c < kMetrics[static_cast<size_t>(m)].cols; ++c) {
      const double x = ma.at(static_cast<Metric>(m), c), y = mb.at(static_cast<Metric>(m), c);
      EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << kMetrics[static_cast<size_t>(m)].name << "[" << c << "]";
    }
  }
}

TEST(FusedBatch, DefaultIntegratorSampleIsTheSameWithAndWithoutBatches) {
  if (!kLanesAreScalarBits)
    GTEST_SKIP() << "x86-64-v3: the scalar fused system is contracted, the lanes are not";
  for (const char* name : {"nominal", "paper", "paper_friction_optimal", "paper_min_actuator_torque"}) {
    SCOPED_TRACE(name);
    expect_same_sample(with_default_integrator(study(name)));
  }
  SCOPED_TRACE("paper, plant_variation");
  StudyConfig variation = with_default_integrator(study("paper"));
  variation.perturbation.mode = UncertaintyMode::kPlantVariation;
  expect_same_sample(variation);
  // The sign law: radau5's Newton iteration fails at t = 0, the same failure both ways.
  StudyConfig sign = with_default_integrator(study("paper"));
  sign.controller.switching = Switching::kSign;
  SCOPED_TRACE("paper, sign");
  expect_same_sample(sign);
  set_fused_batching(true);
}

} // namespace
} // namespace bipedmc
