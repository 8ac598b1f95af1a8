// The fused output rows (sim/fused_recorder.hpp) against the reference recorder (BipedRecorder,
// sim/biped_recorder.hpp): every recorded quantity to 1e-10 relative on random states of random
// setups for every torque distribution, both switching laws and both perturbation modes; whole
// samples with either recorder follow the same trajectory bit for bit and record the same rows
// to rounding; a row the fused path refuses is the reference's, with its status and message.
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "io/study_file.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/fast_path_switches.hpp"
#include "sim/fused_recorder.hpp"
#include "sim/simulate.hpp"

#include "fused_loop.hpp"
#include "loop_variants.hpp"
#include "random_errors.hpp"

namespace bipedmc {
namespace {

StudyConfig study(const std::string& name) {
  return load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml");
}

/// max |a - b| / max(max |b|, floor) over one quantity (0 / 0: the absolute difference).
template <class A, class B> double relative(const A& a, const B& b, double floor = 0.0) {
  const double scale = std::max(b.cwiseAbs().maxCoeff(), floor);
  const double diff = (a - b).cwiseAbs().maxCoeff();
  return scale > 0.0 ? diff / scale : diff;
}

/// Every quantity of the fused row against the reference row; the largest error into `worst`.
void expect_same_row(const SimulationResult& a, const SimulationResult& b, int k, double tol, double& worst) {
  // Quantities that vanish with an exact model (nominal: Delta_D, C Delta_D, K's off-diagonal
  // terms) are rounding noise there, measured against the scale of what they are made of: the
  // torque, the switching gain.
  using Member = const Series SimulationResult::*;
  const auto scale_of = [&](Member m) { return (a.*m).row(k).cwiseAbs().maxCoeff(); };
  const double gain = scale_of(&SimulationResult::switching_gain), torque = scale_of(&SimulationResult::T);
  const std::pair<const char*, Member> series[] = {{"theta", &SimulationResult::theta},
                                                   {"theta_dot", &SimulationResult::theta_dot},
                                                   {"theta_ddot", &SimulationResult::theta_ddot},
                                                   {"T", &SimulationResult::T},
                                                   {"tau", &SimulationResult::tau},
                                                   {"p", &SimulationResult::p},
                                                   {"p_dot", &SimulationResult::p_dot},
                                                   {"p_ref", &SimulationResult::p_ref},
                                                   {"p_dot_ref", &SimulationResult::p_dot_ref},
                                                   {"e", &SimulationResult::e},
                                                   {"s", &SimulationResult::s},
                                                   {"lambda", &SimulationResult::lambda},
                                                   {"grf_rear", &SimulationResult::grf_rear},
                                                   {"grf_front", &SimulationResult::grf_front},
                                                   {"delta_D", &SimulationResult::delta_D},
                                                   {"C_delta_D", &SimulationResult::C_delta_D},
                                                   {"switching_gain", &SimulationResult::switching_gain},
                                                   {"K_diag", &SimulationResult::K_diag},
                                                   {"K_coupling", &SimulationResult::K_coupling}};
  for (const auto& [name, member] : series) {
    const double floor = member == &SimulationResult::delta_D ? torque
                         : member == &SimulationResult::C_delta_D || member == &SimulationResult::K_coupling
                             ? gain
                             : 0.0;
    const double err = relative((b.*member).row(k), (a.*member).row(k), floor);
    worst = std::max(worst, err);
    EXPECT_LE(err, tol) << name << " row " << k << " t = " << a.t[k];
  }
  for (const Eigen::VectorXd SimulationResult::*member :
       {&SimulationResult::mu_required, &SimulationResult::mu_com_bound}) {
    const double x = (a.*member)[k], y = (b.*member)[k];
    if (std::isinf(x) || std::isinf(y)) {
      EXPECT_EQ(x, y);
    } else {
      EXPECT_NEAR(y, x, tol * std::abs(x)) << "mu row " << k;
    }
  }
}

/// 100 random states near the reference of one random setup: every row the fused recorder
/// takes equals the reference recorder's (expect_same_row, 1e-10); every state it refuses the
/// reference rejects.  Counts the fused rows into `seen`, the largest error into `worst`.
void check_random_rows(StudyConfig st, TorqueDistribution distribution, Switching switching,
                       UncertaintyMode mode, std::mt19937_64& rng, int& seen, double& worst) {
  st.controller.distribution = distribution;
  st.controller.switching = switching;
  std::optional<SimulationSetup> found = test::feasible_random_setup(st, mode, rng);
  ASSERT_TRUE(found) << "no feasible design in 20 draws";
  const test::FusedLoop built(std::move(*found));
  constexpr int kRows = 100;
  SimulationResult a, b;
  LoopWorkspace ws_a, ws_b;
  BipedRecorder reference(built.loop, ws_a, a, kRows), stored(built.loop, ws_b, b, kRows);
  const FusedRecorder fused(built.fused, stored);
  std::uniform_real_distribution<double> time(0.0, built.setup.reference.duration());
  for (int k = 0; k < kRows; ++k) {
    const double t = time(rng);
    const State x = test::random_state_near(built.setup.reference.at(t), rng);
    bool reference_failed = false;
    try {
      reference(x, t, k);
    } catch (const SimulationFailure&) {
      reference_failed = true;
    }
    RowValues v;
    if (!fused.fused_row(x, t, v)) {
      EXPECT_TRUE(reference_failed) << "the fused row refused a state the reference records, t = " << t;
      continue;
    }
    ASSERT_FALSE(reference_failed) << "the fused row took a state the reference rejects, t = " << t;
    stored.store(v, t, k);
    ++seen;
    expect_same_row(a, b, k, 1e-10, worst);
    // What the state gives directly is the same bits: p, p_dot, the reference, e.
    EXPECT_EQ(b.p.row(k), a.p.row(k));
    EXPECT_EQ(b.p_ref.row(k), a.p_ref.row(k));
    EXPECT_EQ(b.e.row(k), a.e.row(k));
  }
}

TEST(FusedRecorder, EqualsTheReferenceRowOnRandomStatesForEveryDistributionAndSwitching) {
  const StudyConfig base = study("paper");
  std::mt19937_64 rng(20261223);
  test::for_each_loop_variant([&](const std::string& name, TorqueDistribution distribution,
                                  Switching switching, UncertaintyMode mode) {
    const std::string variant = name + "_" + to_string(switching) + "_" + to_string(mode);
    SCOPED_TRACE(variant);
    int seen = 0;
    double worst = 0.0;
    for (int sample = 0; sample < 3; ++sample)
      check_random_rows(base, distribution, switching, mode, rng, seen, worst);
    // The test is not empty: nearly every state takes the fused row.
    EXPECT_GT(seen, 280);
    RecordProperty(variant + "_worst", test::scientific(worst));
  });
}

/// simulate with the fused rows and with the reference rows (set_fused_rows).
struct BothRows {
  SimulationResult fused, reference;
  explicit BothRows(const StudyConfig& st) {
    fused = simulate(st);
    set_fused_rows(false);
    reference = simulate(st);
    set_fused_rows(true);
  }
};

TEST(FusedRecorder, WholeSamplesFollowTheSameTrajectoryAndRecordTheSameRows) {
  for (const char* name : {"nominal", "paper", "paper_friction_optimal", "paper_min_actuator_torque"}) {
    SCOPED_TRACE(name);
    const StudyConfig st = study(name);
    ASSERT_EQ(st.integrator.rhs, "fused");
    const BothRows both(st);
    const SimulationResult &a = both.reference, &b = both.fused;
    EXPECT_EQ(a.status, b.status);
    // The recorder does not act on the integration: the same steps, evaluations and states.
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);
    ASSERT_EQ(a.t.size(), b.t.size());
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.p, b.p);
    EXPECT_EQ(a.p_dot, b.p_dot);
    EXPECT_EQ(a.e, b.e);
    double worst = 0.0;
    for (int k = 0; k < a.t.size(); ++k)
      expect_same_row(a, b, k, 1e-10, worst);
    RecordProperty(std::string(name) + "_worst", test::scientific(worst));
  }
}

TEST(FusedRecorder, ARowTheFusedPathRefusesIsTheReferencesWithItsMessage) {
  const StudyConfig st = study("paper");
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  State x{};
  x[kStateP + kHipX] = 0.31;
  x[kStateP + kHipY] = 0.70; // above l1 + l2 = 0.634 m
  SimulationResult a, b;
  LoopWorkspace ws_a, ws_b;
  BipedRecorder reference(built.loop, ws_a, a, 3), stored(built.loop, ws_b, b, 3);
  FusedRecorder fused(built.fused, stored);
  RowValues v;
  EXPECT_FALSE(fused.fused_row(x, 0.0, v));
  std::string want, got;
  try {
    reference(x, 0.0, 0);
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.status(), SimStatus::kUnreachable);
    want = f.what();
  }
  try {
    fused(x, 0.0, 0);
  } catch (const SimulationFailure& f) {
    EXPECT_EQ(f.status(), SimStatus::kUnreachable);
    got = f.what();
  }
  EXPECT_FALSE(want.empty());
  EXPECT_EQ(got, want);
  EXPECT_EQ(stored.rows(), 0);
  // A state on the reference is the fused row's, and counts.
  const State on = test::on_reference(built.setup.reference.at(0.02), 1e-3);
  fused(on, 0.02, 0);
  EXPECT_EQ(stored.rows(), 1);
}

} // namespace
} // namespace bipedmc
