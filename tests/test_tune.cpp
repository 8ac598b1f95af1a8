// `bipedmc tune`: the [tune] reader, the gain designs (grid levels exact, Latin hypercube one
// point per stratum), common random numbers (every gain set runs exactly sampler.sample(j), and a
// gain set's rows equal a plain campaign of its gains), the Pareto set and the recommendation on
// synthetic known answers, thread-count and resume invariance, the sweep file read back, and the
// command line (exit statuses, messages naming key and file).
//
// Studies are studies/paper.toml plus a [tune] section; G and M are tiny (one paper sample costs
// ~4 ms of one core).
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/file_verification.hpp"
#include "campaign/sample_evaluation.hpp"
#include "cli_test_util.hpp"
#include "io/hdf5_file.hpp"
#include "io/study_file.hpp"
#include "tune/gain_sets.hpp"
#include "tune/pareto.hpp"
#include "tune/recommendation.hpp"
#include "tune/tune_file.hpp"
#include "tune/tune_objectives.hpp"
#include "tune/tune_sweep.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {
namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

using test::slurp;

/// studies/paper.toml (no [tune] of its own) with `tune` as its [tune] section.
std::string tune_text(const std::string& tune) {
  static const std::string paper = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
  return paper + "\n[tune]\n" + tune + "\n";
}

/// A small Latin hypercube box of three factors (alpha from (21), as the paper study).
const char* const kSmallBox = "lambda_scale = [0.5, 2.0]\n"
                              "sigma_scale = [0.8, 1.6]\n"
                              "epsilon_scale = [0.5, 2.0]\n"
                              "gain_sets = 3\n"
                              "samples = 4\n"
                              "seed = 5\n";

StudyConfig small_study(const std::string& extra = "") {
  return parse_study(tune_text(std::string(kSmallBox) + extra), "small_tune.toml");
}

class TuneDir : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("bipedmc_tune_" + std::to_string(::getpid()) + "_" +
                                        info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// Writes a study file into the test directory.
  std::string study_file(const std::string& name, const std::string& text) const {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  /// Runs the binary with `args` (stdout and stderr to files); returns the exit status.
  int run(const std::string& args, std::string* out = nullptr, std::string* err = nullptr) const {
    const std::string o = path("stdout.txt"), e = path("stderr.txt");
    const std::string cmd = std::string(BIPEDMC_BINARY) + " " + args + " > " + o + " 2> " + e;
    const int status = std::system(cmd.c_str());
    if (out) *out = slurp(o);
    if (err) *err = slurp(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
};

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

template <int N> bool same_bits(const Eigen::Matrix<double, N, 1>& a, const Eigen::Matrix<double, N, 1>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * N) == 0;
}

/// Every stored field of two rows, bit for bit.
bool same_row(const TuneRow& a, const TuneRow& b) {
  return a.status == b.status && same_bits(a.max_abs_e, b.max_abs_e) &&
         same_bits(a.mu_required, b.mu_required) && same_bits(a.peak_tau, b.peak_tau) &&
         same_bits(a.torque_tv, b.torque_tv) && same_bits(a.nu_realized, b.nu_realized) &&
         same_bits(a.nu_design, b.nu_design) && same_bits(a.alpha, b.alpha) &&
         same_bits(a.alpha_margin, b.alpha_margin) && a.requirements_met == b.requirements_met;
}

void expect_same_sweep(const TuneSweep& a, const TuneSweep& b) {
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t k = 0; k < a.rows.size(); ++k)
    EXPECT_TRUE(same_row(a.rows[k], b.rows[k])) << "pair " << k;
  ASSERT_EQ(a.objectives.size(), b.objectives.size());
  for (size_t g = 0; g < a.objectives.size(); ++g)
    for (int k = 0; k < kNumTuneObjectives; ++k)
      EXPECT_TRUE(same_bits(a.objectives[g][static_cast<size_t>(k)], b.objectives[g][static_cast<size_t>(k)]))
          << "gain set " << g << " objective " << kTuneObjectiveNames[static_cast<size_t>(k)];
  EXPECT_EQ(a.pareto, b.pareto);
  EXPECT_EQ(a.recommendation.index, b.recommendation.index);
}

TuneOptions quiet_options(const std::string& out, int threads) {
  TuneOptions o;
  o.out = out;
  o.threads = threads;
  o.progress = false;
  return o;
}

// ---------------------------------------------------------------------------------------
// Study file

TEST(TuneStudy, ReadsEveryKey) {
  const StudyConfig s = parse_study(tune_text("design = \"grid\"\n"
                                              "gain_sets = 9\n"
                                              "grid_points = 4\n"
                                              "spacing = \"log\"\n"
                                              "include_base = false\n"
                                              "lambda_scale = [0.5, 2]\n"
                                              "sigma_scale = 1.5\n"
                                              "eta_scale = [0.75, 1.25]\n"
                                              "epsilon_scale = [1, 3]\n"
                                              "seed = 11\n"
                                              "samples = 17\n"
                                              "tracking_scale = [0.001, 0.002, 0.01]\n"
                                              "mu_max = 0.35\n"
                                              "tau_max = 120\n"
                                              "max_failures = 2\n"
                                              "require_lyapunov = true\n"
                                              "nu_design_max = 0.9\n"
                                              "objective = \"e_q99\"\n"
                                              "pareto = [\"e_worst\", \"chattering\", \"nu_worst\"]\n"),
                                    "t.toml");
  const TuneConfig& t = s.tune;
  EXPECT_EQ(t.design, GainDesign::kGrid);
  EXPECT_EQ(t.gain_sets, 9);
  EXPECT_EQ(t.grid_points, 4);
  EXPECT_TRUE(t.log_spacing);
  EXPECT_FALSE(t.include_base);
  EXPECT_EQ(t.lambda_scale.lo, 0.5);
  EXPECT_EQ(t.lambda_scale.hi, 2.0);
  EXPECT_EQ(t.sigma_scale.lo, 1.5);
  EXPECT_EQ(t.sigma_scale.hi, 1.5);
  EXPECT_FALSE(t.sigma_scale.varied());
  EXPECT_EQ(t.eta_scale.lo, 0.75);
  EXPECT_EQ(t.epsilon_scale.hi, 3.0);
  EXPECT_FALSE(t.alpha_scale.varied());
  EXPECT_EQ(t.seed, 11u);
  EXPECT_EQ(t.samples, 17);
  EXPECT_EQ(t.tracking_scale, Vec3(0.001, 0.002, 0.01));
  EXPECT_EQ(t.mu_max, 0.35);
  EXPECT_EQ(t.tau_max, 120.0);
  EXPECT_EQ(t.max_failures, 2);
  EXPECT_TRUE(t.require_lyapunov);
  EXPECT_EQ(t.nu_design_max, 0.9);
  EXPECT_EQ(t.objective, "e_q99");
  EXPECT_EQ(t.pareto, (std::vector<std::string>{"e_worst", "chattering", "nu_worst"}));
  // Defaults: mu_max from the campaign's mu_limit, no torque limit.
  const StudyConfig d = small_study();
  const TuneConstraints c = tune_constraints(d, d.tune);
  EXPECT_EQ(c.mu_max, d.campaign.mu_limit);
  EXPECT_EQ(c.tau_max, kInf);
  EXPECT_EQ(c.max_failures, 0);
  EXPECT_FALSE(c.require_lyapunov);
  EXPECT_EQ(c.nu_design_max, 1.0);
}

TEST(TuneStudy, EveryObjectiveNameIsAccepted) {
  std::string list;
  for (const char* name : kTuneObjectiveNames)
    list += std::string(list.empty() ? "" : ", ") + "\"" + name + "\"";
  const StudyConfig s = small_study("pareto = [" + list + "]\n");
  ASSERT_EQ(s.tune.pareto.size(), static_cast<size_t>(kNumTuneObjectives));
  for (int k = 0; k < kNumTuneObjectives; ++k)
    EXPECT_EQ(tune_objective(s.tune.pareto[static_cast<size_t>(k)]), k);
}

/// The StudyError of parsing `tune` (or of validate_tune when the parse succeeds).
std::string tune_error(const std::string& tune, const std::string& key_expected) {
  try {
    StudyConfig s = parse_study(tune_text(tune), "bad.toml");
    s.source_path = "bad.toml"; // as load_study sets it
    validate_tune(s, s.tune, TuneOptions{});
  } catch (const StudyError& e) {
    EXPECT_EQ(e.key(), key_expected) << e.what();
    EXPECT_EQ(e.file(), "bad.toml") << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error for [tune] " << tune;
  return "";
}

TEST(TuneStudy, BadKeysNameTheKeyAndTheFile) {
  EXPECT_NE(tune_error("lambda_scale = [2, 1]\n", "tune.lambda_scale").find("lo <= hi"), std::string::npos);
  EXPECT_NE(tune_error("lambda_scale = [0, 1]\n", "tune.lambda_scale").find("must be > 0"),
            std::string::npos);
  EXPECT_NE(tune_error("lambda_scale = [1, 2, 3]\n", "tune.lambda_scale").find("array of 2"),
            std::string::npos);
  EXPECT_NE(tune_error("lambda_scal = [1, 2]\n", "tune.lambda_scal").find("unknown key"), std::string::npos);
  EXPECT_NE(tune_error("design = \"sobol\"\n", "tune.design").find("\"grid\", \"lhs\""), std::string::npos);
  EXPECT_NE(tune_error("sigma_scale = [1, 2]\nobjective = \"speed\"\n", "tune.objective").find("e_worst"),
            std::string::npos);
  EXPECT_NE(
      tune_error("sigma_scale = [1, 2]\npareto = [\"e_worst\", \"e_worst\"]\n", "tune.pareto").find("twice"),
      std::string::npos);
  EXPECT_NE(tune_error("sigma_scale = [1, 2]\npareto = [\"e_worst\"]\n", "tune.pareto").find("at least 2"),
            std::string::npos);
  EXPECT_NE(tune_error("grid_points = 1\n", "tune.grid_points").find(">= 2"), std::string::npos);
  EXPECT_NE(tune_error("samples = 0\n", "tune.samples").find("> 0"), std::string::npos);
  // Cross-section checks (validate_tune): the paper study takes alpha from (21).
  EXPECT_NE(tune_error("alpha_scale = [0.5, 2]\n", "tune.alpha_scale").find("(21)"), std::string::npos);
  EXPECT_NE(tune_error("samples = 3\n", "tune").find("no gain factor is varied"), std::string::npos);
  EXPECT_NE(tune_error("design = \"grid\"\ngrid_points = 1001\nlambda_scale = [1, 2]\nsigma_scale = [1, 2]\n",
                       "tune.grid_points")
                .find("more than"),
            std::string::npos);
}

TEST_F(TuneDir, BadStudyExitsTwoNamingKeyAndFileAndWritesNothing) {
  const std::string study = study_file("bad.toml", tune_text("eta_scale = [1.5, 0.5]\n"));
  std::string err;
  EXPECT_EQ(run("tune " + study + " --out " + path("t.h5") + " --quiet", nullptr, &err), 2);
  EXPECT_NE(err.find(study + ": key 'tune.eta_scale'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("t.h5")));
  const std::string grid =
      study_file("grid.toml", tune_text("design = \"grid\"\nlambda_scale = [1, 2]\nsamples = 2\n"));
  EXPECT_EQ(run("tune " + grid + " --gain-sets 4 --out " + path("t.h5") + " --quiet", nullptr, &err), 2);
  EXPECT_NE(err.find(grid + ": key 'tune.design'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("t.h5")));
}

// ---------------------------------------------------------------------------------------
// Gain designs

TEST(TuneGainDesign, GridLevelsAreExactAndTheLastFactorChangesFastest) {
  TuneConfig t;
  t.design = GainDesign::kGrid;
  t.grid_points = 3;
  t.lambda_scale = {0.5, 2.0};
  t.eta_scale = {1.0, 3.0};
  t.sigma_scale = {1.25, 1.25}; // fixed, not a dimension
  const std::vector<GainSet> sets = design_gain_sets(t);
  ASSERT_EQ(sets.size(), 1u + 9u);
  EXPECT_TRUE(sets[0].base);
  for (double s : sets[0].scale)
    EXPECT_EQ(s, 1.0);
  const double lambda_levels[3] = {0.5, 1.25, 2.0}, eta_levels[3] = {1.0, 2.0, 3.0};
  for (int i = 0; i < 9; ++i) {
    const GainSet& g = sets[static_cast<size_t>(1 + i)];
    EXPECT_FALSE(g.base);
    EXPECT_EQ(g.scale[kLambdaScale], lambda_levels[i / 3]) << i;
    EXPECT_EQ(g.scale[kEtaScale], eta_levels[i % 3]) << i;
    EXPECT_EQ(g.scale[kSigmaScale], 1.25);
    EXPECT_EQ(g.scale[kEpsilonScale], 1.0);
    EXPECT_EQ(g.unit[kLambdaScale], (i / 3) / 2.0);
    EXPECT_TRUE(std::isnan(g.unit[kSigmaScale]));
  }
  // Log spacing: geometric levels, the ends exact.
  t.log_spacing = true;
  t.include_base = false;
  const std::vector<GainSet> log_sets = design_gain_sets(t);
  ASSERT_EQ(log_sets.size(), 9u);
  EXPECT_EQ(log_sets[0].scale[kLambdaScale], 0.5);
  EXPECT_NEAR(log_sets[3].scale[kLambdaScale], 1.0, 1e-15);
  EXPECT_EQ(log_sets[8].scale[kLambdaScale], 2.0);
  EXPECT_NEAR(log_sets[1].scale[kEtaScale], std::sqrt(3.0), 1e-15);
  EXPECT_EQ(log_sets[8].scale[kEtaScale], 3.0);
}

TEST(TuneGainDesign, LatinHypercubeHasOnePointPerStratumOfEveryFactor) {
  TuneConfig t;
  t.lambda_scale = {0.5, 2.0};
  t.sigma_scale = {0.5, 2.0};
  t.epsilon_scale = {0.25, 4.0};
  t.eta_scale = {0.8, 1.2};
  t.seed = 3;
  for (const bool log_spacing : {false, true}) {
    t.log_spacing = log_spacing;
    for (const long n : {1L, 7L, 64L}) {
      const std::vector<GainSet> sets = design_gain_sets(t, n);
      ASSERT_EQ(sets.size(), static_cast<size_t>(n + 1));
      for (int f : varied_factors(t)) {
        const ScaleRange& r = factor_range(t, static_cast<GainFactor>(f));
        std::set<long> strata;
        for (long i = 1; i <= n; ++i) {
          const GainSet& g = sets[static_cast<size_t>(i)];
          const double u = g.unit[static_cast<size_t>(f)];
          ASSERT_GE(u, 0.0);
          ASSERT_LT(u, 1.0);
          strata.insert(static_cast<long>(std::floor(u * static_cast<double>(n))));
          const double expected = log_spacing ? r.lo * std::pow(r.hi / r.lo, u) : r.lo + u * (r.hi - r.lo);
          EXPECT_NEAR(g.scale[static_cast<size_t>(f)], expected, 1e-14)
              << kGainFactorNames[static_cast<size_t>(f)];
          EXPECT_GE(g.scale[static_cast<size_t>(f)], r.lo);
          EXPECT_LE(g.scale[static_cast<size_t>(f)], r.hi);
        }
        EXPECT_EQ(strata.size(), static_cast<size_t>(n)) << kGainFactorNames[static_cast<size_t>(f)];
      }
      EXPECT_EQ(sets[1].scale[kAlphaScale], 1.0); // not varied
    }
  }
  // Another seed, another design.
  TuneConfig other = t;
  other.seed = 4;
  EXPECT_NE(design_gain_sets(t, 8)[1].scale, design_gain_sets(other, 8)[1].scale);
}

TEST(TuneGainDesign, FactorsScaleTheBaseVectors) {
  ControllerConfig base;
  GainSet g;
  g.scale = {2.0, 0.5, 1.5, 0.25, 3.0};
  const ControllerConfig c = apply_gain_set(base, g);
  EXPECT_EQ(c.Lambda, base.Lambda * 2.0);
  EXPECT_EQ(c.sigma, base.sigma * 0.5);
  EXPECT_EQ(c.eta, base.eta * 1.5);
  EXPECT_EQ(c.epsilon, base.epsilon * 0.25);
  EXPECT_EQ(c.alpha, base.alpha * 3.0);
  EXPECT_EQ(c.k_min, base.k_min);
}

// ---------------------------------------------------------------------------------------
// Pareto set and recommendation

TEST(TunePareto, SyntheticKnownAnswer) {
  // 2-D: (1,5) (2,3) (4,1) are the front; (3,4) is dominated by (2,3), (5,5) by all; the
  // duplicate (2,3) stays; (1,6) is dominated by (1,5) (equal in one, worse in the other).
  const std::vector<std::vector<double>> points = {{1, 5}, {2, 3}, {3, 4}, {4, 1}, {5, 5}, {2, 3}, {1, 6}};
  EXPECT_EQ(pareto_set(points), (std::vector<char>{1, 1, 0, 1, 0, 1, 0}));
  // 3-D: a point on no 2-D front can be non-dominated in 3-D.
  const std::vector<std::vector<double>> p3 = {{1, 1, 9}, {2, 2, 1}, {3, 3, 3}, {2, 2, 2}};
  EXPECT_EQ(pareto_set(p3), (std::vector<char>{1, 1, 0, 0}));
  // +inf (a failed gain set) is dominated by any finite point that is no worse elsewhere; NaN is +inf.
  const std::vector<std::vector<double>> pinf = {{kInf, 1}, {2, 1}, {std::nan(""), 0.5}};
  EXPECT_EQ(pareto_set(pinf), (std::vector<char>{0, 1, 1}));
  EXPECT_TRUE(dominates({1, 2}, {1, 3}));
  EXPECT_FALSE(dominates({1, 3}, {1, 3}));
  EXPECT_FALSE(dominates({0, 4}, {1, 3}));
}

TuneObjectives objectives(double e, double mu, double tau, double lyapunov = 0, double failures = 0) {
  TuneObjectives o{};
  o[kEWorst] = e;
  o[kEQ99] = e;
  o[kMuWorst] = mu;
  o[kTauPeak] = tau;
  o[kLyapunovViolations] = lyapunov;
  o[kFailures] = failures;
  return o;
}

TEST(TuneRecommendation, LeastObjectiveAmongTheSetsMeetingTheConstraints) {
  TuneConstraints c;
  c.mu_max = 0.4;
  c.tau_max = 100.0;
  c.max_failures = 0;
  c.require_lyapunov = true;
  const std::vector<TuneObjectives> o = {
      objectives(0.1, 0.45, 50),       // least error, mu too high
      objectives(0.3, 0.40, 100),      // feasible (limits are inclusive)
      objectives(0.5, 0.20, 50),       // feasible, larger error
      objectives(0.2, 0.30, 101),      // torque too high
      objectives(0.25, 0.30, 50, 1),   // a Lyapunov violation
      objectives(0.05, 0.30, 50, 0, 1) // a failed sample
  };
  Recommendation r = recommend(o, c, kEWorst, 10);
  EXPECT_EQ(r.index, 1);
  EXPECT_EQ(r.feasible, 2);
  EXPECT_NE(r.reason.find("gain set 1"), std::string::npos) << r.reason;
  // Without the Lyapunov requirement set 4 is feasible and better.
  c.require_lyapunov = false;
  EXPECT_EQ(recommend(o, c, kEWorst, 10).index, 4);
  // Another objective: least mu among the feasible ones.
  EXPECT_EQ(recommend(o, c, kMuWorst, 10).index, 2);
  // A margin on the design nu of (20): set 4 (nu 0.97) is out, set 2 (0.8) is in.
  std::vector<TuneObjectives> with_nu = o;
  for (size_t g = 0; g < with_nu.size(); ++g)
    with_nu[g][kNuDesignWorst] = g == 4 ? 0.97 : g == 1 ? 0.95 : 0.8;
  c.nu_design_max = 0.9;
  r = recommend(with_nu, c, kEWorst, 10);
  EXPECT_EQ(r.index, 2);
  EXPECT_NE(r.reason.find("nu_design_worst <= 0.9"), std::string::npos) << r.reason;
  c.nu_design_max = 1.0;
  // Nothing feasible: no recommendation, the closest set by relative violation.
  c.mu_max = 0.1;
  r = recommend(o, c, kEWorst, 10);
  EXPECT_EQ(r.index, -1);
  EXPECT_EQ(r.feasible, 0);
  EXPECT_EQ(r.closest, 2); // mu 0.2 / 0.1 - 1 = 1 is the least excess
  EXPECT_NE(r.reason.find("no gain set satisfies"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("closest: gain set 2 (mu_worst = 0.2)"), std::string::npos) << r.reason;
}

// When every gain set fails and every objective is +inf (a failure is the worst value), the
// closest set is the one whose samples break the constraints least often, then least badly —
// not set 0 for its index (issue #28: "recommends gain set 0 with 200 failures, although set 10
// had 141").
TEST(TuneRecommendation, RanksFailingSetsByHowManySamplesBreakAConstraintThenHowBadly) {
  TuneConstraints c;
  c.mu_max = 0.4;
  c.tau_max = std::numeric_limits<double>::infinity();
  const auto row = [](SimStatus s, double mu) {
    TuneRow r;
    r.status = static_cast<std::int64_t>(s);
    r.mu_required = mu;
    r.nu_realized = Vec3::Constant(0.5);
    return r;
  };
  // Set 0: 10 failures of 10; set 1: 7 failures and 3 ok under the limit; set 2: 7 failures and
  // 3 ok over it (10 breaking); set 3: 7 failures, 3 ok, one of them over the limit by 5 %.  A
  // failure's mu is NaN (no value): every mu_worst is +inf.
  const double none = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::vector<TuneRow>> rows(4);
  for (int j = 0; j < 10; ++j) {
    rows[0].push_back(row(SimStatus::kSlip, none));
    rows[1].push_back(j < 7 ? row(SimStatus::kContactLost, none) : row(SimStatus::kOk, 0.3));
    rows[2].push_back(j < 7 ? row(SimStatus::kContactLost, none) : row(SimStatus::kOk, 0.5));
    rows[3].push_back(j < 7 ? row(SimStatus::kContactLost, none) : row(SimStatus::kOk, j == 9 ? 0.42 : 0.3));
  }
  std::vector<TuneObjectives> o;
  std::vector<FailureSeverity> severity;
  for (const auto& r : rows) {
    o.push_back(compute_objectives(r, Vec3::Ones()));
    severity.push_back(failure_severity(r, c));
  }
  for (const TuneObjectives& x : o)
    EXPECT_EQ(x[kMuWorst], std::numeric_limits<double>::infinity()); // every objective tells nothing
  EXPECT_EQ(severity[0].samples, 10);
  EXPECT_EQ(severity[1].samples, 7);
  EXPECT_EQ(severity[2].samples, 10);
  EXPECT_EQ(severity[3].samples, 8);
  const Recommendation r = recommend(o, c, kEWorst, 10, &severity);
  EXPECT_EQ(r.index, -1);
  EXPECT_EQ(r.closest, 1);
  EXPECT_NE(r.reason.find("7 of 10 samples break a constraint"), std::string::npos) << r.reason;
  // With max_failures = 6, set 1 (1 failure beyond) beats set 3 (1 beyond + 1 over the limit).
  c.max_failures = 6;
  for (size_t g = 0; g < rows.size(); ++g)
    severity[g] = failure_severity(rows[g], c);
  EXPECT_EQ(severity[1].samples, 1);
  EXPECT_EQ(severity[3].samples, 2);
  EXPECT_EQ(recommend(o, c, kEWorst, 10, &severity).closest, 1);
}

// Issue #28: [requirements] constrain the sweep.  Every pair's row says whether the sample meets
// every entry (as a campaign of that gain set evaluates it); a gain set with one sample that breaks
// one is not feasible, and the closest is the one whose samples break them least often.
TEST_F(TuneDir, RequirementsConstrainTheSweep) {
  // mu_available 0.2: the small sweep's samples (mu_required about 0.25 to 0.3) break it.
  StudyConfig study = small_study("\n[requirements]\nmu_available = 0.2\ncontact_kept = true\n");
  const TuneSweep sweep = run_tune(study, study.tune, quiet_options(path("r.h5"), 2));
  ASSERT_TRUE(sweep.complete);
  ASSERT_TRUE(sweep.constraints.requirements);
  long broken = 0;
  for (long g = 0; g < sweep.size(); ++g) {
    long n = 0;
    for (long j = 0; j < sweep.samples; ++j) {
      const TuneRow& r = sweep.row(g, j);
      ASSERT_TRUE(r.requirements_met == 0 || r.requirements_met == 1);
      // The row's verdict is the requirement's own on the row's values (mu and status).
      const bool expected = r.status == 0 && r.mu_required <= 0.2;
      EXPECT_EQ(r.requirements_met == 1, expected) << g << " " << j;
      n += r.requirements_met == 0;
    }
    EXPECT_EQ(sweep.requirement_failures[static_cast<size_t>(g)], n);
    broken += n;
    const bool feasible =
        check_constraints(sweep.objectives[static_cast<size_t>(g)], sweep.constraints, sweep.samples, n)
            .all();
    if (n > 0) {
      EXPECT_FALSE(feasible);
    }
  }
  ASSERT_GT(broken, 0) << "the requirement must bind somewhere for the test to mean anything";
  if (sweep.recommendation.index >= 0) {
    EXPECT_EQ(sweep.requirement_failures[static_cast<size_t>(sweep.recommendation.index)], 0);
  }
  // The file keeps the verdicts: a resumed sweep reads them back.
  TuneOptions resume = quiet_options(path("r.h5"), 1);
  resume.resume = true;
  const TuneSweep again = run_tune(study, study.tune, resume);
  expect_same_sweep(sweep, again);
  EXPECT_EQ(again.requirement_failures, sweep.requirement_failures);
}

TEST(TuneObjectives, FromRowsWithFailuresAndViolations) {
  std::vector<TuneRow> rows(100);
  for (int j = 0; j < 100; ++j) {
    TuneRow& r = rows[static_cast<size_t>(j)];
    r.status = 0;
    r.max_abs_e = Vec3(1e-3 * j, 0.0, 0.5e-3 * j); // tracking error j (scale 1 mm)
    r.mu_required = 0.01 * j;
    r.peak_tau = Vec6::Constant(j);
    r.torque_tv = Vec6::Constant(1.0);
    r.nu_realized = Vec3::Constant(0.5);
    r.nu_design = Vec3(0.9, 0.7, 0.01 * j);
  }
  TuneObjectives o = compute_objectives(rows, Vec3::Constant(1e-3));
  EXPECT_DOUBLE_EQ(o[kEWorst], 99.0);
  EXPECT_DOUBLE_EQ(o[kEQ99], 98.0); // rank ceil(0.99 * 100) = 99 of 0..99
  EXPECT_DOUBLE_EQ(o[kMuWorst], 0.99);
  EXPECT_EQ(o[kTauPeak], 99.0);
  EXPECT_EQ(o[kChattering], 6.0);
  EXPECT_EQ(o[kNuWorst], 0.5);
  EXPECT_EQ(o[kNuDesignWorst], 0.99);
  EXPECT_EQ(o[kLyapunovViolations], 0.0);
  EXPECT_EQ(o[kFailures], 0.0);
  rows[3].nu_realized[1] = 1.0; // realized (20) violated
  rows[4].status = static_cast<std::int64_t>(SimStatus::kDesignInfeasible);
  rows[4].max_abs_e.setConstant(std::nan(""));
  rows[4].mu_required = std::nan("");
  rows[4].peak_tau.setConstant(std::nan(""));
  rows[4].torque_tv.setConstant(std::nan(""));
  rows[4].nu_realized.setConstant(std::nan(""));
  o = compute_objectives(rows, Vec3::Constant(1e-3));
  EXPECT_EQ(o[kEWorst], kInf);
  EXPECT_DOUBLE_EQ(o[kEQ99], 99.0);
  EXPECT_EQ(o[kMuWorst], kInf);
  EXPECT_EQ(o[kTauPeak], kInf);
  EXPECT_EQ(o[kChattering], kInf);
  EXPECT_EQ(o[kNuWorst], 1.0);
  EXPECT_EQ(o[kNuDesignWorst], kInf); // the design_infeasible sample
  EXPECT_EQ(o[kLyapunovViolations], 2.0);
  EXPECT_EQ(o[kFailures], 1.0);
  // A closed-loop failure (a slip) is a sample where (20)-(21) did not hold, and its values
  // (censored: known only up to the slip) count as the worst, whatever they were.
  SampleMetrics slipped;
  slipped.values.fill(0.001);
  slipped.status = SimStatus::kSlip;
  rows[5] = tune_row_of(slipped);
  EXPECT_TRUE(std::isnan(rows[5].mu_required));
  o = compute_objectives(rows, Vec3::Constant(1e-3));
  EXPECT_EQ(o[kLyapunovViolations], 3.0);
  EXPECT_EQ(o[kFailures], 2.0);
}

// ---------------------------------------------------------------------------------------
// Common random numbers

TEST_F(TuneDir, CommonRandomNumbersReuseTheSameSamples) {
  StudyConfig study = small_study();
  study.source_path = study_file("crn.toml", study.source_text);
  TuneSweep sweep = plan_sweep(study, study.tune, TuneOptions{});
  ASSERT_EQ(sweep.size(), 4); // base + 3
  ASSERT_EQ(sweep.samples, 4);
  const Sampler sampler(study.campaign.design, study.uncertainty, sweep.samples, study.campaign.seed);
  for (long j = 0; j < sweep.samples; ++j)
    EXPECT_EQ(sweep.perturbations[static_cast<size_t>(j)], sampler.sample(j)) << "sample " << j;
  EXPECT_NE(sweep.perturbations[0], sweep.perturbations[1]);
  evaluate_sweep(study, sweep, 2);
  ASSERT_EQ(sweep.pending(), 0);
  // Every pair (g, j) is exactly evaluate_sample(gain set g's study, sampler.sample(j)) ...
  for (long g = 0; g < sweep.size(); ++g) {
    const CampaignStudy sg = study_for_gain_set(study, sweep, g);
    for (long j = 0; j < sweep.samples; ++j) {
      std::string message;
      const TuneRow expected = tune_row_of(evaluate_sample(sg, sampler.sample(j), message));
      EXPECT_TRUE(same_row(sweep.row(g, j), expected)) << "gain set " << g << ", sample " << j;
    }
  }
  // ... and the gain sets differ only by their gains: the same sample gives different rows.
  EXPECT_FALSE(same_row(sweep.row(1, 0), sweep.row(2, 0)));
  // The base gain set's rows equal a plain campaign of the study (same seed, N = M).
  CampaignOptions co;
  co.out = path("campaign.h5");
  co.samples = sweep.samples;
  co.threads = 2;
  co.progress = false;
  run_campaign(study, co);
  const CampaignFile campaign = CampaignFile::open_read(co.out);
  const std::vector<double> e = campaign.read_metric(kMetrics[kMaxAbsE], 0, sweep.samples);
  const std::vector<double> mu = campaign.read_metric(kMetrics[kMuRequired], 0, sweep.samples);
  const std::vector<double> nu = campaign.read_metric(kMetrics[kNuRealized], 0, sweep.samples);
  const std::vector<double> values = campaign.read_perturbations(0, sweep.samples);
  const std::vector<std::int64_t> status = campaign.read_all_status();
  for (long j = 0; j < sweep.samples; ++j) {
    const TuneRow& r = sweep.row(0, j);
    EXPECT_EQ(r.status, status[static_cast<size_t>(j)]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(same_bits(r.max_abs_e[i], e[static_cast<size_t>(3 * j + i)])) << j;
      EXPECT_TRUE(same_bits(r.nu_realized[i], nu[static_cast<size_t>(3 * j + i)])) << j;
    }
    EXPECT_TRUE(same_bits(r.mu_required, mu[static_cast<size_t>(j)])) << j;
    for (int c = 0; c < kNumSampled; ++c)
      EXPECT_EQ(sweep.perturbations[static_cast<size_t>(j)][static_cast<size_t>(c)],
                values[static_cast<size_t>(j * kNumSampled + c)]);
  }
  // The samples follow the campaign's seed: another seed, other samples.
  StudyConfig other = study;
  other.campaign.seed += 1;
  EXPECT_NE(plan_sweep(other, other.tune, TuneOptions{}).perturbations[0], sweep.perturbations[0]);
}

TEST_F(TuneDir, EachSampleRunsWithItsImplementationFactorsAndNoiseStreamAsTheCampaignsRow) {
  // A sampled controller whose rate, encoder resolution and noise level are factors of
  // [implementation_uncertainty]: pair (0, j) must be the campaign's row j, factors and sensing
  // stream (campaign.seed, j) included (the sweep ran every sample at the study's own
  // implementation and stream 0 before issue #28).
  StudyConfig study = parse_study(tune_text(kSmallBox) + "[implementation]\n"
                                                         "control_rate = 5000\n"
                                                         "noise_theta = [1e-7, 1e-7, 1e-7, 1e-7, 1e-7]\n"
                                                         "[implementation_uncertainty]\n"
                                                         "control_rate = [2500, 5000]\n"
                                                         "encoder_bits = [22, 24]\n"
                                                         "noise_scale = [0.5, 2]\n",
                                  "factors_tune.toml");
  study.source_path = study_file("factors_tune.toml", study.source_text);
  TuneSweep sweep = plan_sweep(study, study.tune, TuneOptions{});
  const Sampler sampler(study.campaign.design, study.uncertainty, sweep.samples, study.campaign.seed);
  ASSERT_EQ(sweep.factors.size(), static_cast<size_t>(sweep.samples));
  for (long j = 0; j < sweep.samples; ++j)
    for (int k = 0; k < kNumFactors; ++k)
      EXPECT_TRUE(same_bits(sweep.factors[static_cast<size_t>(j)][static_cast<size_t>(k)],
                            sampler.factor_values(j)[static_cast<size_t>(k)]));
  EXPECT_NE(sweep.factors[0][kFactorControlRate], sweep.factors[1][kFactorControlRate]);
  evaluate_sweep(study, sweep, 2);
  ASSERT_EQ(sweep.pending(), 0);
  CampaignOptions co;
  co.out = path("campaign.h5");
  co.samples = sweep.samples;
  co.threads = 2;
  co.progress = false;
  run_campaign(study, co);
  const CampaignFile campaign = CampaignFile::open_read(co.out);
  const std::vector<double> e = campaign.read_metric(kMetrics[kMaxAbsE], 0, sweep.samples);
  const std::vector<double> mu = campaign.read_metric(kMetrics[kMuRequired], 0, sweep.samples);
  const std::vector<double> nu = campaign.read_metric(kMetrics[kNuRealized], 0, sweep.samples);
  const std::vector<std::int64_t> status = campaign.read_all_status();
  for (long j = 0; j < sweep.samples; ++j) {
    const TuneRow& r = sweep.row(0, j);
    EXPECT_EQ(r.status, status[static_cast<size_t>(j)]) << j;
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(same_bits(r.max_abs_e[i], e[static_cast<size_t>(3 * j + i)])) << j;
      EXPECT_TRUE(same_bits(r.nu_realized[i], nu[static_cast<size_t>(3 * j + i)])) << j;
    }
    EXPECT_TRUE(same_bits(r.mu_required, mu[static_cast<size_t>(j)])) << j;
  }
}

TEST_F(TuneDir, VerifyFindsAStatusCodeOrAShapeOutOfPlaceInATuneFile) {
  // The file fuzzer's mutant (seed 18060, mutant 18): /metrics/status with a value -2.
  StudyConfig study = small_study();
  run_tune(study, study.tune, quiet_options(path("t.h5"), 2));
  EXPECT_TRUE(verify_file(path("t.h5")).sound());
  {
    H5File f = H5File::open(path("t.h5"), H5File::Access::kReadWrite);
    H5Dataset status = f.root().open_group("metrics").open_dataset("status");
    H5Array<std::int64_t> codes = status.read_ints();
    ASSERT_EQ(codes.shape.size(), 2u);
    codes.values[0] = -2;
    status.write_rows(0, codes.values.data(), codes.shape[0], codes.shape[1]);
  }
  const FileVerification v = verify_file(path("t.h5"));
  ASSERT_FALSE(v.sound());
  EXPECT_NE(v.findings.front().find("/metrics/status"), std::string::npos) << v.findings.front();
}

TEST_F(TuneDir, TheSweepFileStoresTheSamplesOnceForEveryGainSet) {
  StudyConfig study = small_study();
  const TuneSweep sweep = run_tune(study, study.tune, quiet_options(path("t.h5"), 2));
  ASSERT_TRUE(sweep.complete);
  const H5File file = H5File::open(path("t.h5"));
  const H5Group root = file.root();
  const H5Array<double> samples = root.read_doubles("samples");
  ASSERT_EQ(samples.shape, (std::vector<hsize_t>{4, static_cast<hsize_t>(kNumSampled)}));
  const Sampler sampler(study.campaign.design, study.uncertainty, 4, study.campaign.seed);
  for (long j = 0; j < 4; ++j)
    for (int c = 0; c < kNumSampled; ++c)
      EXPECT_EQ(samples(static_cast<size_t>(j), static_cast<size_t>(c)),
                sampler.sample(j)[static_cast<size_t>(c)]);
}

// ---------------------------------------------------------------------------------------
// Threads, file, resume

TEST_F(TuneDir, OneThreadEqualsTwoThreadsBitForBit) {
  const StudyConfig study = small_study();
  const TuneSweep one = run_tune(study, study.tune, quiet_options(path("one.h5"), 1));
  const TuneSweep two = run_tune(study, study.tune, quiet_options(path("two.h5"), 2));
  ASSERT_TRUE(one.complete && two.complete);
  EXPECT_EQ(one.threads, 1);
  EXPECT_EQ(two.threads, 2);
  expect_same_sweep(one, two);
  // The stored datasets too.
  const H5File a = H5File::open(path("one.h5")), b = H5File::open(path("two.h5"));
  for (const char* name : {"metrics/max_abs_e", "metrics/peak_tau", "metrics/nu_realized",
                           "objectives/e_worst", "objectives/chattering", "samples", "gain_sets/Lambda"}) {
    const H5Array<double> x = a.root().read_doubles(name), y = b.root().read_doubles(name);
    ASSERT_EQ(x.shape, y.shape) << name;
    EXPECT_EQ(0, std::memcmp(x.values.data(), y.values.data(), x.values.size() * sizeof(double))) << name;
  }
}

TEST_F(TuneDir, TheSweepFileReadsBack) {
  const StudyConfig study = small_study("tau_max = 200\nrequire_lyapunov = true\n");
  const TuneSweep s = run_tune(study, study.tune, quiet_options(path("t.h5"), 2));
  ASSERT_TRUE(s.complete);
  EXPECT_TRUE(test::temporaries_beside(path("t.h5")).empty());
  const H5File file = H5File::open(path("t.h5"));
  const H5Group root = file.root();
  const hsize_t g = 4, m = 4;
  EXPECT_EQ(root.read_string_attribute("kind"), "tune");
  EXPECT_EQ(root.read_int_attribute("gain_sets"), 4);
  EXPECT_EQ(root.read_int_attribute("samples"), 4);
  EXPECT_EQ(root.read_int_attribute("complete"), 1);
  EXPECT_EQ(root.read_int_attribute("recommended"), s.recommendation.index);
  EXPECT_EQ(root.read_string_attribute("recommendation"), s.recommendation.reason);
  EXPECT_EQ(root.read_string_attribute("study_text"), study.source_text);
  EXPECT_EQ(root.open_group("tune").read_double_attribute("tau_max"), 200.0);
  EXPECT_EQ(root.open_group("tune").read_double_attribute("mu_max"), study.campaign.mu_limit);
  EXPECT_EQ(root.open_group("tune").read_int_attribute("require_lyapunov"), 1);
  EXPECT_EQ(root.open_group("tune").read_doubles_attribute("lambda_scale"), (std::vector<double>{0.5, 2.0}));
  EXPECT_TRUE(root.contains("controller/Lambda")); // write_configuration: the base gains
  EXPECT_EQ(root.read_ints("metrics/status").shape, (std::vector<hsize_t>{g, m}));
  EXPECT_EQ(root.read_doubles("metrics/tracking_error").shape, (std::vector<hsize_t>{g, m}));
  EXPECT_EQ(root.read_doubles("metrics/max_abs_e").shape, (std::vector<hsize_t>{g, m, 3}));
  EXPECT_EQ(root.read_doubles("metrics/peak_tau").shape, (std::vector<hsize_t>{g, m, 6}));
  EXPECT_EQ(root.read_doubles("gain_sets/scale").shape, (std::vector<hsize_t>{g, 5}));
  EXPECT_EQ(root.read_doubles("gain_sets/eta").shape, (std::vector<hsize_t>{g, 5}));
  const H5Array<double> e = root.read_doubles("metrics/max_abs_e");
  const H5Array<double> lambda = root.read_doubles("gain_sets/Lambda");
  for (size_t k = 0; k < g; ++k) {
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(lambda(k, static_cast<size_t>(i)), s.controllers[k].Lambda[i]);
    for (size_t j = 0; j < m; ++j)
      EXPECT_EQ(e.values[(k * m + j) * 3 + 1],
                s.row(static_cast<long>(k), static_cast<long>(j)).max_abs_e[1]);
  }
  for (int k = 0; k < kNumTuneObjectives; ++k) {
    const H5Array<double> o =
        root.read_doubles(std::string("objectives/") + kTuneObjectiveNames[static_cast<size_t>(k)]);
    ASSERT_EQ(o.values.size(), g);
    for (size_t i = 0; i < g; ++i)
      EXPECT_EQ(o.values[i], s.objectives[i][static_cast<size_t>(k)])
          << kTuneObjectiveNames[static_cast<size_t>(k)];
  }
  const H5Array<std::int64_t> pareto = root.read_ints("pareto");
  std::vector<std::int64_t> expected;
  for (size_t i = 0; i < g; ++i)
    if (s.pareto[i]) expected.push_back(static_cast<std::int64_t>(i));
  EXPECT_EQ(pareto.values, expected);
  EXPECT_FALSE(expected.empty());
  // h5dump reads it too (when installed).
  if (std::system("command -v h5dump > /dev/null 2>&1") == 0) {
    EXPECT_EQ(std::system(("h5dump -H " + path("t.h5") + " > /dev/null 2>&1").c_str()), 0);
  }
}

TEST_F(TuneDir, ResumedEqualsUninterrupted) {
  const StudyConfig study = small_study();
  const TuneSweep full = run_tune(study, study.tune, quiet_options(path("full.h5"), 2));
  // Stopped (as by SIGINT) after a few pairs: the file keeps them, the others pending.  One
  // thread, so that the stop lands after the third pair whatever the load (with two, the other
  // thread could finish every pair before the calling thread ticks: CI under ctest -j2 did).
  TuneOptions o = quiet_options(path("part.h5"), 1);
  o.tick = [](long finished, long) {
    if (finished >= 3) g_stop_signal.store(SIGINT);
  };
  const TuneSweep part = run_tune(study, study.tune, o);
  EXPECT_FALSE(part.complete);
  EXPECT_EQ(part.signal, SIGINT);
  EXPECT_GT(part.pending(), 0);
  EXPECT_LT(part.pending(), static_cast<long>(part.rows.size()));
  {
    const H5File f = H5File::open(path("part.h5"));
    EXPECT_EQ(f.root().read_int_attribute("complete"), 0);
    EXPECT_EQ(f.root().read_int_attribute("recommended"), -1);
    EXPECT_FALSE(f.root().contains("objectives"));
    const H5Array<std::int64_t> st = f.root().read_ints("metrics/status");
    EXPECT_EQ(std::count(st.values.begin(), st.values.end(), -1), part.pending());
  }
  // A new run refuses to replace it; --resume of another study is refused.
  EXPECT_THROW(run_tune(study, study.tune, quiet_options(path("part.h5"), 2)), CampaignRefused);
  TuneOptions other = quiet_options(path("part.h5"), 2);
  other.resume = true;
  const StudyConfig changed = small_study("tau_max = 7\n");
  EXPECT_THROW(run_tune(changed, changed.tune, other), CampaignMismatch);
  TuneOptions resume = quiet_options(path("part.h5"), 1);
  resume.resume = true;
  const TuneSweep done = run_tune(study, study.tune, resume);
  ASSERT_TRUE(done.complete);
  EXPECT_EQ(done.computed, part.pending());
  expect_same_sweep(full, done);
}

TEST_F(TuneDir, SigintKeepsAValidPartialFileThatResumeCompletes) {
  // 9 gain sets x 2048 samples (~5 s on 2 cores here with the default integrator, > 1 s on a
  // machine 4x faster), interrupted after 0.4 s.
  const std::string study = study_file("sig.toml", tune_text("lambda_scale = [0.5, 2.0]\n"
                                                             "eta_scale = [0.8, 1.2]\n"
                                                             "gain_sets = 8\n"
                                                             "samples = 2048\n"));
  const std::string out = path("sig.h5");
  const test::Child child =
      test::start({"tune", study, "--out", out, "--threads", "2", "--quiet"}, path("sig"));
  ASSERT_GT(child.pid, 0); // started (never kill(-1, ...))
  ::usleep(400000);
  ::kill(child.pid, SIGINT);
  const test::Outcome o = test::finish(child);
  ASSERT_EQ(o.term_signal, 0) << "killed by signal " << o.term_signal;
  ASSERT_EQ(o.exit_code, 128 + SIGINT) << o.err;
  EXPECT_NE(o.err.find("--resume"), std::string::npos);
  EXPECT_TRUE(test::temporaries_beside(out).empty());
  long pending = 0;
  {
    const H5File f = H5File::open(out);
    EXPECT_EQ(f.root().read_int_attribute("complete"), 0);
    const H5Array<std::int64_t> st = f.root().read_ints("metrics/status");
    ASSERT_EQ(st.values.size(), 18432u);
    pending = std::count(st.values.begin(), st.values.end(), -1);
  }
  EXPECT_GT(pending, 0);
  EXPECT_LT(pending, 18432);
  std::string stdout_text;
  EXPECT_EQ(run("tune " + study + " --out " + out + " --threads 2 --quiet --resume", &stdout_text), 0);
  EXPECT_NE(stdout_text.find(std::to_string(pending) + " simulations by this run"), std::string::npos)
      << stdout_text;
  const H5File f = H5File::open(out);
  EXPECT_EQ(f.root().read_int_attribute("complete"), 1);
  const H5Array<std::int64_t> st = f.root().read_ints("metrics/status");
  EXPECT_EQ(std::count(st.values.begin(), st.values.end(), -1), 0);
}

TEST_F(TuneDir, CommandLinePrintsTheTableAndTheRecommendation) {
  const std::string study = study_file("cli.toml", tune_text(std::string(kSmallBox) + "tau_max = 500\n"));
  std::string out, err;
  ASSERT_EQ(run("tune " + study + " --out " + path("t.h5") + " --json " + path("t.json") + " --threads 2",
                &out, &err),
            0)
      << out << err;
  EXPECT_NE(out.find("recommended     gain set"), std::string::npos) << out;
  EXPECT_NE(out.find("pareto set"), std::string::npos) << out;
  EXPECT_NE(out.find("lambda_scale"), std::string::npos) << out;
  EXPECT_NE(err.find("progress: "), std::string::npos) << err;     // plain progress lines (not a terminal)
  EXPECT_NE(err.find(" simulations ("), std::string::npos) << err; // it counts (gain set, sample) pairs
  EXPECT_TRUE(fs::exists(path("t.json")));
  // An existing file is not replaced without --force (exit 2), with --force it is.
  EXPECT_EQ(run("tune " + study + " --out " + path("t.h5") + " --quiet", nullptr, &err), 2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_EQ(
      run("tune " + study + " --out " + path("t.h5") + " --quiet --force --samples 2 --gain-sets 2", &out),
      0);
  EXPECT_EQ(H5File::open(path("t.h5")).root().read_int_attribute("samples"), 2);
  // --write-study: the base study with the recommended gains, readable as a study.
  ASSERT_EQ(
      run("tune " + study + " --out " + path("w.h5") + " --quiet --write-study " + path("best.toml"), &out),
      0);
  const StudyConfig best = load_study(path("best.toml"));
  const std::int64_t r = H5File::open(path("w.h5")).root().read_int_attribute("recommended");
  ASSERT_GE(r, 0);
  const H5Array<double> lambda = H5File::open(path("w.h5")).root().read_doubles("gain_sets/Lambda");
  const H5Array<double> eta = H5File::open(path("w.h5")).root().read_doubles("gain_sets/eta");
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(best.controller.Lambda[i], lambda(static_cast<size_t>(r), static_cast<size_t>(i)));
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(best.controller.eta[i], eta(static_cast<size_t>(r), static_cast<size_t>(i)));
  EXPECT_TRUE(best.controller.alpha_from_epsilon);
  EXPECT_EQ(best.uncertainty.side, BoundSide::kOneSided);
  // Constraints nothing meets: exit 1 with the closest gain set named.
  const std::string tight = study_file("tight.toml", tune_text(std::string(kSmallBox) + "tau_max = 1\n"));
  EXPECT_EQ(run("tune " + tight + " --out " + path("tight.h5") + " --quiet", &out, &err), 1);
  EXPECT_NE(err.find("no gain set satisfies"), std::string::npos) << err;
  EXPECT_NE(out.find("closest: gain set"), std::string::npos) << out;
  EXPECT_EQ(H5File::open(path("tight.h5")).root().read_int_attribute("recommended"), -1);
}

} // namespace
} // namespace bipedmc
