// Hardening (issue #11): non-finite values end a sample with a named status, a stop request
// is answered inside a sample, the estimated model's reachability matters only to the design
// of alpha, and the command line refuses nonsense in one line before any work starts.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "campaign/campaign_block.hpp"
#include "cli_test_util.hpp"
#include "control/lyapunov_design.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/simulate.hpp"

namespace fs = std::filesystem;

namespace bipedmc {
namespace {

StudyConfig study(const std::string& name) {
  return load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml");
}

std::string study_path(const std::string& name) {
  return std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml";
}

/// No NaN in any series of the result (mu_required may be +inf where contact is lost).
void expect_no_nan(const SimulationResult& r) {
  for (const Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T, &r.tau, &r.p, &r.p_dot, &r.p_ref,
                          &r.p_dot_ref, &r.e, &r.s, &r.lambda, &r.grf_rear, &r.grf_front, &r.delta_D,
                          &r.C_delta_D, &r.switching_gain, &r.K_diag, &r.K_coupling}) {
    EXPECT_TRUE(s->allFinite());
  }
  EXPECT_FALSE(r.mu_required.array().isNaN().any());
  EXPECT_FALSE(r.mu_com_bound.array().isNaN().any());
  EXPECT_TRUE(r.controller.alpha.allFinite());
  EXPECT_TRUE(r.nu.allFinite());
}

TEST(Numerical, AnOverflowingGainEndsTheSampleAsNumericalWithTimeAndQuantity) {
  StudyConfig st = study("paper");
  st.controller.Lambda.setConstant(1e300); // beyond the study file's range: through the API only
  st.controller.alpha_from_epsilon = false;
  const SimulationResult r = simulate(st);
  EXPECT_EQ(r.status, SimStatus::kNumerical) << r.message;
  EXPECT_STREQ(to_string(r.status), "numerical");
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("at t = "), std::string::npos) << r.message;
  expect_no_nan(r);
}

TEST(Numerical, AnOverflowingMassNeverStoresANaN) {
  StudyConfig st = study("paper");
  st.robot.m.setConstant(1e300);
  st.controller.alpha_from_epsilon = false;
  SimulationResult r;
  try {
    r = simulate(st);
  } catch (const DesignError&) {
    return; // refused before any integration: nothing stored either
  }
  EXPECT_NE(r.status, SimStatus::kOk) << r.message;
  expect_no_nan(r);
}

TEST(Cancel, ASetStopFlagEndsTheIntegrationAtTheNextStep) {
  const StudyConfig st = study("paper");
  const SimulationSetup setup = make_setup(st, st.perturbation.mode, st.perturbation.errors);
  std::atomic<int> stop{0};
  EXPECT_NO_THROW(simulate(setup, st.initial, st.integrator, &stop));
  stop = 15;
  EXPECT_THROW(simulate(setup, st.initial, st.integrator, &stop), ode::Cancelled);
}

TEST(Cancel, AStopDuringABlockKeepsTheFinishedSamplesAndLeavesTheRestPending) {
  StudyConfig st = study("paper");
  const Sampler sampler(st.campaign.design, st.uncertainty, 16, st.campaign.seed);
  const std::vector<char> pending(8, 1);
  const BlockResult all = compute_block(st, sampler, 0, pending, 1);
  EXPECT_EQ(all.count(), 8);
  // The stop arrives after the second sample: the samples after it are not computed.
  const BlockResult part = compute_block(st, sampler, 0, pending, 1, [](long finished, long) {
    if (finished == 2) g_stop_signal = SIGINT;
  });
  g_stop_signal = 0;
  EXPECT_EQ(part.count(), 2);
  for (size_t k = 0; k < pending.size(); ++k) {
    if (!part.computed[k]) continue;
    EXPECT_EQ(part.rows[k].status, all.rows[k].status);
    for (size_t j = 0; j < all.rows[k].values.size(); ++j) {
      if (j == static_cast<size_t>(kMetrics[kWallTime].offset)) continue;
      const double a = all.rows[k].values[j], b = part.rows[k].values[j];
      EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << k << " " << j;
    }
  }
}

TEST(Reachability, OnlyTheDesignOfAlphaNeedsTheEstimateToReachTheReference) {
  StudyConfig st = study("nominal");
  // The controller's model has legs 10 % too short for the reference; the plant is nominal.
  st.perturbation.mode = UncertaintyMode::kModelError;
  st.perturbation.errors = RelativeErrors{};
  st.perturbation.errors.l.setConstant(-0.1);
  st.controller.alpha_from_epsilon = true;
  EXPECT_THROW(make_setup(st, st.perturbation.mode, st.perturbation.errors), DesignError);
  st.controller.alpha_from_epsilon = false; // alpha given: the sample runs
  const SimulationSetup setup = make_setup(st, st.perturbation.mode, st.perturbation.errors);
  EXPECT_TRUE(setup.nu.allFinite());
  const SimulationResult r = simulate(setup, st.initial, st.integrator);
  EXPECT_NE(r.status, SimStatus::kUnreachable) << r.message;
  EXPECT_NE(r.status, SimStatus::kDesignInfeasible) << r.message;
  EXPECT_EQ(r.t.size(), 101);
}

// ---------------------------------------------------------------------------------------
// The command line

using test::CliRun;
using test::run;

class HardeningCli : public test::TempDirTest {
protected:
  HardeningCli() : TempDirTest("bipedmc_hardening") {}
  /// Exit 2 with exactly one line that contains every `needle`.
  static void expect_one_line_refusal(const CliRun& r, std::initializer_list<std::string> needles) {
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    for (const std::string& n : needles)
      EXPECT_NE(r.output.find(n), std::string::npos) << n << " in: " << r.output;
  }
};

TEST_F(HardeningCli, IntegerOptionsAreRefusedInOneLineWithTheirRealRange) {
  const std::string out = (dir_ / "c.h5").string();
  const std::string paper = study_path("paper");
  expect_one_line_refusal(run("campaign " + paper + " --out " + out + " --seed -3"),
                          {"--seed", "[0, 18446744073709551615]", "'-3'"});
  expect_one_line_refusal(run("campaign " + paper + " --out " + out + " --samples 0"),
                          {"--samples", "[1, 9223372036854775807]", "'0'"});
  expect_one_line_refusal(run("campaign " + paper + " --out " + out + " --samples 99999999999999999999"),
                          {"--samples"});
  expect_one_line_refusal(run("campaign " + paper + " --out " + out + " --threads 2.5"), {"--threads"});
  expect_one_line_refusal(run("simulate " + paper + " --out " + out + " --sample -1"), {"--sample"});
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(HardeningCli, StudyValuesOutsideTheirPlausibleRangeOrOverflowingAreRefused) {
  struct Case {
    const char* text;
    const char* key;
    const char* reason;
  };
  for (const Case& c :
       {Case{"[integrator]\nmax_steps = 99999999999999999999\n", "integrator.max_steps", "64-bit"},
        Case{"[integrator]\nmax_steps = 9223372036854775807\n", "integrator.max_steps", "in [1, 1e+12]"},
        Case{"[campaign]\nseed = -5\n", "campaign.seed", ">= 0"},
        Case{"[controller]\nsigma = [1e200, 5, 20]\n", "controller.sigma", "[0, 10000]"},
        Case{"[controller]\nLambda = [1e300, 30, 30]\n", "controller.Lambda", "(0, 1000]"},
        Case{"[robot]\nm = [1e300, 5, 14, 5, 2]\n", "robot.m", "[0.001, 1000]"},
        Case{"[controller]\nswitching = \"sign\"\n", "controller.switching", "rk4"}}) {
    const std::string path = write("bad.toml", c.text);
    const CliRun r = run("simulate " + path + " --out " + (dir_ / "s.h5").string());
    expect_one_line_refusal(r, {path, c.key, c.reason});
  }
  EXPECT_FALSE(fs::exists(dir_ / "s.h5"));
  // The limits themselves, written as such, are values, not overflow.
  const std::string seed = write("seed.toml", "[campaign]\nseed = 9223372036854775807\n");
  EXPECT_NO_THROW(load_study(seed));
  // sign switching with the fixed-step stepper is allowed.
  const std::string sign =
      write("sign.toml", "[controller]\nswitching = \"sign\"\n[integrator]\nstepper = \"rk4\"\n");
  EXPECT_NO_THROW(load_study(sign));
}

TEST_F(HardeningCli, OutputPathsAreCheckedBeforeAnyWork) {
  const std::string paper = study_path("paper");
  const fs::path sub = dir_ / "sub";
  fs::create_directories(sub);
  expect_one_line_refusal(run("campaign " + paper + " --force --out " + sub.string()),
                          {sub.string(), "is a directory"});
  expect_one_line_refusal(run("campaign " + paper + " --out " + (dir_ / "missing" / "c.h5").string()),
                          {"does not exist"});
  expect_one_line_refusal(run("simulate " + paper + " --out " + sub.string()), {"is a directory"});
  EXPECT_TRUE(test::temporaries_beside(sub.string()).empty());
  EXPECT_TRUE(fs::is_empty(sub));

  // design --output / --json and tune --json / --write-study replace a file only with --force.
  const std::string existing = write("existing.toml", "precious");
  expect_one_line_refusal(run("design " + paper + " --output " + existing), {existing, "--force"});
  expect_one_line_refusal(run("design " + paper + " --json " + existing), {existing, "--force"});
  expect_one_line_refusal(run("tune " + study_path("paper_tune") + " --out " + (dir_ / "t.h5").string() +
                              " --write-study " + existing),
                          {existing, "--force"});
  EXPECT_EQ(test::slurp(existing), "precious");
  EXPECT_FALSE(fs::exists(dir_ / "t.h5"));
}

TEST_F(HardeningCli, ResumingACompleteFileAndMergingMissingShardsSayWhatHappened) {
  // The paper's study in blocks of 8 samples, without a worst-case search.
  std::string text = test::slurp(study_path("paper"));
  text.replace(text.find("block = 128"), 11, "block = 8");
  text.replace(text.find("worst_case_starts = 3"), 21, "worst_case_starts = 0");
  const std::string path = write("small.toml", text);
  // 24 samples in blocks of 8 (--samples overrides the study's N): 3 blocks, 3 shards.
  const std::string c = (dir_ / "c.h5").string();
  CliRun r = run("campaign " + path + " --samples 24 --no-search --quiet --out " + c);
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("campaign " + path + " --samples 24 --no-search --resume --out " + c);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("nothing to compute"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("0/0"), std::string::npos) << r.output;

  std::string shards;
  for (int k = 0; k < 2; ++k) {
    const std::string s = (dir_ / ("s" + std::to_string(k) + ".h5")).string();
    r = run("campaign " + path + " --samples 24 --no-search --quiet --shard " + std::to_string(k) +
            "/3 --out " + s);
    ASSERT_EQ(r.status, 0) << r.output;
    shards += " " + s;
  }
  r = run("merge " + (dir_ / "m.h5").string() + shards);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("still pending"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("every shard"), std::string::npos) << r.output;
}

} // namespace
} // namespace bipedmc
