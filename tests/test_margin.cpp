// Robustness margins (src/margin/README.md): the bisection on a synthetic limit with a known
// margin, the cap where a scaled lower bound reaches -1, one-at-a-time margins of a synthetic
// limit function with known per-parameter limits, the failure mode in words, and a small real
// `bipedmc margin` run (exit statuses, the same margin file on 1 and 2 threads).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/sample_evaluation.hpp"
#include "io/hdf5_file.hpp"
#include "io/study_file.hpp"
#include "margin/margin.hpp"
#include "requirements/requirements.hpp"

namespace bipedmc::margin {
namespace {

namespace fs = std::filesystem;

TEST(MarginBisection, FindsAKnownMarginToTheTolerance) {
  for (const double k_true : {1.37, 0.3, 5.01, 1.0}) {
    const double tol = 0.01;
    int calls = 0;
    const Bracket b = bisect_margin(
        [&](double k) {
          ++calls;
          return k <= k_true;
        },
        1.0, 8.0, tol);
    EXPECT_FALSE(b.capped);
    EXPECT_FALSE(b.below_min);
    EXPECT_LE(b.k_pass, k_true) << k_true;
    EXPECT_GT(b.k_fail, k_true) << k_true;
    EXPECT_LE(b.k_fail - b.k_pass, tol * b.k_fail) << k_true;
    EXPECT_EQ(calls, static_cast<int>(b.steps.size()));
    // Bracketing by doubling or halving (at most 4 steps here), then about log2(1/tol) = 7.
    EXPECT_LE(calls, 4 + 8) << k_true;
  }
}

TEST(MarginBisection, ReportsTheCapAndAFailureBelowTheSmallestScale) {
  const Bracket capped = bisect_margin([](double) { return true; }, 1.0, 2.475, 0.01);
  EXPECT_TRUE(capped.capped);
  EXPECT_EQ(capped.k_pass, 2.475);
  EXPECT_EQ(capped.k_fail, kInf);
  ASSERT_EQ(capped.steps.size(), 3u); // 1, 2, the cap
  EXPECT_EQ(capped.steps.back().k, 2.475);
  const Bracket never = bisect_margin([](double) { return false; }, 1.0, 8.0, 0.01, 1.0 / 16.0);
  EXPECT_TRUE(never.below_min);
  EXPECT_EQ(never.k_pass, 0.0);
  EXPECT_EQ(never.k_fail, 1.0 / 16.0);
  // A start above the cap starts at the cap.
  const Bracket high = bisect_margin([](double k) { return k <= 0.5; }, 4.0, 1.0, 0.01);
  EXPECT_EQ(high.steps.front().k, 1.0);
  EXPECT_LE(high.k_pass, 0.5);
  EXPECT_GT(high.k_fail, 0.5);
}

TEST(MarginScan, FindsEveryChangeOfANonMonotonePredicateAndTheMarginAboveTheLastPass) {
  // Passes on [0.2, 1.37] only (too fast below 0.2, too slow above 1.37: a rate window).
  const auto window = [](double k) { return k >= 0.2 && k <= 1.37; };
  std::vector<double> grid;
  for (double k = 1.0 / 64.0; k < 8.0; k *= 4.0)
    grid.push_back(k);
  grid.push_back(8.0);
  const double tol = 0.01;
  int calls = 0;
  const Scan scan = scan_margin(
      [&](double k) {
        ++calls;
        return window(k);
      },
      1.0, grid, 8.0, tol);
  ASSERT_EQ(scan.changes.size(), 2u);
  EXPECT_FALSE(scan.changes[0].pass_below); // fails at the faster end, passes above
  EXPECT_LT(scan.changes[0].k_lo, 0.2);
  EXPECT_GE(scan.changes[0].k_hi, 0.2);
  EXPECT_TRUE(scan.changes[1].pass_below);
  EXPECT_LE(scan.changes[1].k_lo, 1.37);
  EXPECT_GT(scan.changes[1].k_hi, 1.37);
  for (const Change& c : scan.changes)
    EXPECT_LE(c.k_hi - c.k_lo, tol * c.k_hi);
  EXPECT_EQ(scan.margin.k_pass, scan.changes[1].k_lo);
  EXPECT_EQ(scan.margin.k_fail, scan.changes[1].k_hi);
  EXPECT_EQ(calls, static_cast<int>(scan.steps.size())) << "every k evaluated once";
  EXPECT_EQ(scan.steps.front().k, 1.0);
  // A plain bisection from k = 1 sees only the upper change and calls it the margin.
  const Bracket b = bisect_margin(window, 1.0, 8.0, tol, 1.0 / 64.0);
  EXPECT_NEAR(b.k_pass, 1.37, 0.02);
  // Never passes: below_min at the smallest scanned k; always: capped at the cap.
  const Scan never = scan_margin([](double) { return false; }, 1.0, grid, 8.0, tol);
  EXPECT_TRUE(never.margin.below_min);
  EXPECT_EQ(never.margin.k_fail, 1.0 / 64.0);
  EXPECT_TRUE(never.changes.empty());
  const Scan always = scan_margin([](double) { return true; }, 1.0, grid, 8.0, tol);
  EXPECT_TRUE(always.margin.capped);
  EXPECT_EQ(always.margin.k_pass, 8.0);
  // Monotone: the one change, the same bracket a bisection gives to the tolerance.
  const Scan mono = scan_margin([](double k) { return k <= 2.5; }, 1.0, grid, 8.0, tol);
  ASSERT_EQ(mono.changes.size(), 1u);
  EXPECT_LE(mono.margin.k_pass, 2.5);
  EXPECT_GT(mono.margin.k_fail, 2.5);
}

TEST(MarginBox, CapsTheScaleWhereALowerBoundWouldReachMinusOne) {
  UncertaintyConfig u; // symmetric, m and I 0.4, l and d 0.1
  u.bound.I(2) = 0.5;  // the largest bound sets the cap
  const double cap = physical_cap(u, 0.99);
  EXPECT_DOUBLE_EQ(cap, 0.99 / 0.5);
  const UncertaintyConfig s = scaled_parameter_box(u, cap);
  const auto b = sampled_bounds(s);
  double lowest = 0.0;
  for (int i = 0; i < kNumSampledParams; ++i)
    lowest = std::min(lowest, -b[static_cast<size_t>(i)]);
  EXPECT_NEAR(lowest, -0.99, 1e-15);
  EXPECT_GT(lowest, -1.0);
  EXPECT_DOUBLE_EQ(b[0], 0.4 * cap);
  // A one-sided box never reaches -1: its lower bounds stay 0.
  u.side = BoundSide::kOneSided;
  EXPECT_EQ(physical_cap(u, 0.99), kInf);
  // The initial-state axis: the study's bounds, or the unit direction, times k; parameters 0.
  MarginConfig c;
  const UncertaintyConfig init = scaled_initial_box(u, c, 3.0);
  EXPECT_EQ(init.bound.m.norm(), 0.0);
  EXPECT_DOUBLE_EQ(init.p_error_bound(1), 3e-3);
  EXPECT_DOUBLE_EQ(init.p_dot_error_bound(2), 3e-2);
  u.p_error_bound = Vec3(2e-3, 0, 0);
  EXPECT_DOUBLE_EQ(scaled_initial_box(u, c, 3.0).p_error_bound(0), 6e-3);
  EXPECT_EQ(scaled_initial_box(u, c, 3.0).p_dot_error_bound.norm(), 0.0);
  EXPECT_EQ(scaled_parameter_box(u, 2.0).p_error_bound.norm(), 0.0);
}

/// A synthetic limit function: coordinate j of the 20 passes within [-lo_j, hi_j].
struct SyntheticLimits {
  std::array<double, kNumSampledParams> lo{}, hi{};
  PointCheck operator()(const std::array<double, kNumSampled>& v) const {
    PointCheck c;
    c.point = v;
    c.met = {1};
    c.all_met = true;
    for (int j = 0; j < kNumSampledParams; ++j) {
      const double x = v[static_cast<size_t>(j)];
      if (x > hi[static_cast<size_t>(j)] || x < -lo[static_cast<size_t>(j)]) c.all_met = false;
    }
    if (!c.all_met) c.met = {0}, c.first_failed = 0;
    return c;
  }
};

TEST(MarginOneAtATime, FindsKnownPerParameterLimitsAndGroups) {
  SyntheticLimits f;
  for (int j = 0; j < kNumSampledParams; ++j) {
    f.hi[static_cast<size_t>(j)] = 0.05 + 0.23 * j; // 0.05 .. 4.42, the last ones above oat_max = 2
    f.lo[static_cast<size_t>(j)] = 0.02 + 0.05 * j; // 0.02 .. 0.97, the last above lower_cap = 0.9
  }
  Requirement q;
  q.kind = RequirementKind::kMu;
  q.name = "mu_required";
  q.limit = 0.4;
  const std::vector<Requirement> reqs{q};
  UncertaintyConfig u;
  MarginConfig c;
  c.oat_max = 2.0;
  c.lower_cap = 0.9;
  c.tolerance = 0.005;
  for (int threads : {1, 2}) {
    const std::vector<OatMargin> oat = one_at_a_time(f, reqs, u, c, threads);
    ASSERT_EQ(oat.size(), static_cast<size_t>(2 * kNumOatItems));
    for (const OatMargin& o : oat) {
      double limit = 0.0;
      if (o.item < kNumSampledParams) {
        limit = o.direction > 0 ? f.hi[static_cast<size_t>(o.item)] : f.lo[static_cast<size_t>(o.item)];
      } else {
        limit = kInf; // a group breaks at its weakest link
        for (int j = 0; j < kNumLinks; ++j) {
          const auto i = static_cast<size_t>((o.item - kNumSampledParams) * kNumLinks + j);
          limit = std::min(limit, o.direction > 0 ? f.hi[i] : f.lo[i]);
        }
      }
      const std::string what = oat_item_name(o.item) + (o.direction > 0 ? " up" : " down");
      const double cap = o.direction > 0 ? c.oat_max : c.lower_cap;
      if (limit >= cap) {
        EXPECT_TRUE(o.bracket.capped) << what;
        EXPECT_EQ(o.bracket.k_pass, cap) << what;
        EXPECT_EQ(o.breaks, -1) << what;
      } else {
        EXPECT_LE(o.bracket.k_pass, limit) << what;
        EXPECT_GT(o.bracket.k_fail, limit) << what;
        EXPECT_LE(o.bracket.k_fail - o.bracket.k_pass, c.tolerance * o.bracket.k_fail) << what;
        EXPECT_EQ(o.breaks, 0) << what;
      }
    }
  }
  EXPECT_EQ(oat_item_name(0), "m1");
  EXPECT_EQ(oat_item_name(kNumSampledParams + 2), "l (all links)");
  const auto g = oat_point(kNumSampledParams + 3, -0.2);
  EXPECT_EQ(g[15], -0.2);
  EXPECT_EQ(g[19], -0.2);
  EXPECT_EQ(g[14], 0.0);
}

// One worst-case search (issue #32): the margin's level at k = 1 of studies/paper_margin.toml is
// the campaign's search (corners, then DIRECT-L and BOBYQA with the contact held) run to its
// budget, so it reaches the campaign's worst mu of the same box, 0.4707 (results/
// worst_case_search.md), with the same 600 simulations; its first violation, where the margin's
// own search used to stop, was 0.4278.  The stored worst point is its own metrics again.
TEST(MarginLevel, ReachesTheCampaignsWorstCaseOfTheSameBox) {
  const StudyConfig study = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper_margin.toml");
  MarginOptions o;
  o.threads = 2;
  o.progress = false;
  const DeterministicLevel L = deterministic_level(study, study.margin, o, study.uncertainty, false, 1.0);
  EXPECT_FALSE(L.pass);
  EXPECT_EQ(L.found_by, "search of mu_required");
  const double mu = L.worst.metrics.at(kMuRequired);
  EXPECT_GT(mu, 0.4706) << "the level's search stops short of the campaign's worst case";
  EXPECT_LT(mu, 0.4720);
  // Each requirement's search to the end of its budget, or to NLopt's own convergence.
  const int R = static_cast<int>(requirement_list(study.requirements, study.controller).size());
  EXPECT_LE(L.evaluations, 16 + R * study.margin.evaluations);
  EXPECT_GT(L.evaluations, 16 + R * study.margin.evaluations / 2);
  const PointEvaluation again = evaluate_point(study, L.worst.point);
  EXPECT_EQ(again.metrics.at(kMuRequired), mu);
}

TEST(MarginFailureMode, NamesTheRequirementTheFootAndTheLargestCoordinates) {
  Requirement q;
  q.kind = RequirementKind::kNormalForce;
  q.name = "min_normal_force";
  q.limit = 5.0;
  const std::vector<Requirement> reqs{q};
  SampleMetrics m;
  m.values.fill(0.0);
  m.at(kMinNormalForce, 0) = 200.0;
  m.at(kMinNormalForce, 1) = -3.2;
  PointCheck c = check_metrics(reqs, m);
  ASSERT_FALSE(c.all_met);
  c.point[2] = 0.92;  // m3
  c.point[10] = -0.1; // l1
  c.point[5] = 0.05;  // I1
  c.point[0] = 0.01;  // m1: the fourth largest, left out
  EXPECT_EQ(failure_mode(reqs, c),
            "front foot unloads: min F_y = -3.2 N < 5 N with m3 +92 %, l1 -10 %, I1 +5 %");
  EXPECT_GT(violation(q, m), 0.0);
  m.at(kMinNormalForce, 1) = 5.0; // the bound included
  EXPECT_TRUE(check_metrics(reqs, m).all_met);
  EXPECT_EQ(violation(q, m), 0.0);
  m.status = SimStatus::kIntegrationFailed; // no complete DSP: never a pass
  EXPECT_EQ(violation(q, m), kInf);
  EXPECT_FALSE(check_metrics(reqs, m).all_met);
}

TEST(MarginFailureMode, ASlipBreaksTheFrictionRequirementAndIsNamedAsASlip) {
  // Tracking first in the list, then mu: a sample that slipped with its tracking within the bound
  // up to the slip breaks mu_required (src/requirements/README.md, "Failures"), and the table
  // names the slip, not the first column.
  Requirement e, mu;
  e.kind = RequirementKind::kTracking;
  e.index = 0;
  e.name = "max_abs_e_x_h";
  e.limit = 1e-4;
  mu.kind = RequirementKind::kMu;
  mu.name = "mu_required";
  mu.limit = 0.4;
  const std::vector<Requirement> reqs{e, mu};
  SampleMetrics m;
  m.values.fill(0.0);
  m.status = SimStatus::kSlip;
  m.at(kMaxAbsE, 0) = 5e-5;
  m.at(kMuRequired, 0) = 0.41;
  PointCheck c = check_metrics(reqs, m);
  c.message = "slip at the front foot at t = 0.01 s: |F_x| / F_y = 0.41 > ground_mu = 0.4";
  ASSERT_FALSE(c.all_met);
  EXPECT_EQ(c.first_failed, 1);
  EXPECT_EQ(c.met, (std::vector<char>{1, 0}));
  EXPECT_EQ(failure_mode(reqs, c).rfind("a foot slips (status slip: slip at the front foot", 0), 0u)
      << failure_mode(reqs, c);
  EXPECT_EQ(violation(mu, m), kInf);
  EXPECT_LT(violation(e, m), 0.0);
  m.status = SimStatus::kContactLost; // a lost contact: the friction requirement too
  EXPECT_EQ(violation(mu, m), kInf);
  m.status = SimStatus::kDesignUnreachable;
  EXPECT_EQ(check_metrics(reqs, m).first_failed, 0);
  c = check_metrics(reqs, m);
  EXPECT_EQ(failure_mode(reqs, c).rfind("the design of (20)-(21) gives no controller (design_unreachable", 0),
            0u)
      << failure_mode(reqs, c);
}

// ---------------------------------------------------------------------------------------------
// The command on a small real study

class MarginCommand : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("bipedmc_margin_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  int run(const std::string& args, std::string* err = nullptr) const {
    const std::string cmd =
        std::string(BIPEDMC_BINARY) + " " + args + " > " + path("out.txt") + " 2> " + path("err.txt");
    const int status = std::system(cmd.c_str());
    if (err) *err = slurp(path("err.txt"));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  /// The paper's study with cheap margin settings and the given [requirements] text.
  std::string study(const std::string& requirements) const {
    std::string text = slurp(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml");
    text += requirements;
    text += "\n[margin]\nsamples = 6\ntolerance = 0.25\nk_max = 2\nevaluations = 3\noat_max = 1\n";
    const std::string p = path("study.toml");
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  fs::path dir_;
};

TEST_F(MarginCommand, RefusesAStudyWithoutRequirements) {
  std::string err;
  EXPECT_EQ(run("margin " + study("") + " --json " + path("m.json") + " --markdown " + path("m.md"), &err),
            2);
  EXPECT_NE(err.find("[requirements]"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(path("m.json")));
}

TEST_F(MarginCommand, GivesTheSameMarginsOnOneAndTwoThreadsAndRefusesToOverwrite) {
  // mu <= 0.4 holds over the paper's box (k = 1) and breaks by k = 2 (mu 0.33 at the k = 1 corner).
  const std::string s = study("\n[requirements]\nmu_available = 0.34\ncontact_kept = true\nyield = 0.5\n"
                              "confidence = 0.9\n");
  std::string err;
  const std::string common = "margin " + s + " --only parameters,oat";
  ASSERT_EQ(run(common + " -j 1 --json " + path("a.json") + " --markdown " + path("a.md"), &err), 0) << err;
  EXPECT_NE(err.find("margin: parameters, deterministic, k = 1"), std::string::npos) << err;
  ASSERT_EQ(run(common + " -j 2 -q --json " + path("b.json") + " --markdown " + path("b.md"), &err), 0)
      << err;
  EXPECT_TRUE(err.empty()) << err;
  auto a = nlohmann::json::parse(slurp(path("a.json")));
  auto b = nlohmann::json::parse(slurp(path("b.json")));
  EXPECT_EQ(a["threads"], 1);
  EXPECT_EQ(b["threads"], 2);
  for (auto* j : {&a, &b})
    j->erase("threads"), j->erase("wall_time_s");
  EXPECT_EQ(a.dump(), b.dump());
  // Known answers of this box: k = 1 passes at its worst case, the margin lies in (1, 2).
  const auto& det = a["parameters"]["deterministic"];
  EXPECT_GE(det["k_star"].get<double>(), 1.0);
  EXPECT_LT(det["k_star"].get<double>(), 2.0);
  EXPECT_EQ(det["binding_requirement"], "mu_required");
  EXPECT_EQ(a["one_at_a_time"].size(), 48u);
  EXPECT_TRUE(a["initial_state"].is_null()); // --only: the initial-state axis did not run
  EXPECT_EQ(a["parameters"]["probabilistic"]["levels"][0]["n"], 6);
  // The same outputs again: refused without --force (exit 2, nothing changed), replaced with it.
  EXPECT_EQ(run(common + " -q --json " + path("a.json") + " --markdown " + path("c.md"), &err), 2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("c.md")));
}

TEST_F(MarginCommand, ExitsOneWhenTheStudysOwnBoxFails) {
  // mu <= 0.2 fails at the paper's corners (0.33): k*_det < 1.
  const std::string s = study("\n[requirements]\nmu_available = 0.2\n");
  std::string err;
  EXPECT_EQ(
      run("margin " + s + " --only parameters -q --json " + path("m.json") + " --markdown " + path("m.md"),
          &err),
      1)
      << err;
  const auto j = nlohmann::json::parse(slurp(path("m.json")));
  EXPECT_LT(j["parameters"]["deterministic"]["k_star"].get<double>(), 1.0);
  EXPECT_FALSE(j["parameters"].contains("probabilistic")); // no yield: no probabilistic margin
}

TEST_F(MarginCommand, WritesTheFailingPointAsAStudyThatSimulateRunsAgain) {
  // Issue #29: --write-study writes the parameter box's failing point; its [perturbation] and
  // [initial] are the JSON's point bit for bit, and `simulate` of it needs the friction the margin
  // stored for that point.
  const std::string s = study("\n[requirements]\nmu_available = 0.2\n");
  std::string err;
  const std::string point = path("point.toml");
  ASSERT_EQ(run("margin " + s + " --only parameters -q --json " + path("m.json") + " --markdown " +
                    path("m.md") + " --write-study " + point,
                &err),
            1)
      << err;
  const auto j = nlohmann::json::parse(slurp(path("m.json")));
  const auto& failure = j["parameters"]["deterministic"]["failure"];
  const StudyConfig written = load_study(point);
  const RelativeErrors& e = written.perturbation.errors;
  const Vec5* groups[] = {&e.m, &e.I, &e.l, &e.d};
  for (int g = 0; g < 4; ++g)
    for (int i = 0; i < kNumLinks; ++i) {
      const std::string name = kSampledNames[static_cast<size_t>(5 * g + i)];
      EXPECT_EQ((*groups[g])[i], failure["point"][name].get<double>()) << name;
    }
  EXPECT_NE(slurp(point).find("failing point at k = "), std::string::npos) << slurp(point);
  ASSERT_EQ(run("simulate " + point + " --out " + path("p.h5"), &err), 0) << err;
  const H5Array<double> mu = H5File::open(path("p.h5")).root().read_doubles("trajectory/mu_required");
  double mu_max = 0.0;
  for (double x : mu.values)
    mu_max = std::max(mu_max, x);
  EXPECT_EQ(mu_max, failure["values"]["mu_required"].get<double>());
  // Refused before any work when no box axis runs; an existing file needs --force.
  EXPECT_EQ(run("margin " + s + " --only oat -q --json " + path("o.json") + " --markdown " + path("o.md") +
                    " --write-study " + path("o.toml"),
                &err),
            2);
  EXPECT_NE(err.find("add parameters or initial"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("o.json")));
  EXPECT_EQ(run("margin " + s + " --only parameters -q --json " + path("m2.json") + " --markdown " +
                    path("m2.md") + " --write-study " + point,
                &err),
            2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
}

TEST_F(MarginCommand, StopsAtOnceWhenTheNominalRobotFails) {
  // mu <= 0.1 fails for the nominal robot already (it needs 0.24): no scale of the box passes,
  // and no bisection runs (issue #29: it used to halve k down to 1/1024 with a search at each).
  const std::string s = study("\n[requirements]\nmu_available = 0.1\nyield = 0.5\nconfidence = 0.9\n");
  std::string err;
  EXPECT_EQ(run("margin " + s + " --only parameters,initial -q --json " + path("m.json") + " --markdown " +
                    path("m.md"),
                &err),
            1)
      << err;
  const auto j = nlohmann::json::parse(slurp(path("m.json")));
  for (const char* axis : {"parameters", "initial_state"}) {
    const auto& det = j[axis]["deterministic"];
    EXPECT_EQ(det["fails_at_nominal"], true) << axis;
    EXPECT_EQ(det["k_star"], 0.0) << axis;
    EXPECT_EQ(det["levels"].size(), 1u) << axis << ": only the nominal level";
    EXPECT_EQ(det["binding_requirement"], "mu_required") << axis;
    EXPECT_EQ(j[axis]["probabilistic"]["levels"].size(), 0u) << axis;
  }
  EXPECT_EQ(j["simulations"], 1) << "the nominal robot alone";
  const std::string md = slurp(path("m.md"));
  EXPECT_NE(md.find("the nominal robot already fails"), std::string::npos) << md;
}

TEST_F(MarginCommand, FindsTheMinimumControlRateAndTheLargestDelayOfTheBox) {
  // The paper's box with mu <= 0.4 and contact kept: under zero-order hold its all-upper corner
  // (the paper's case) needs about 2.05 kHz (results/implementation/README.md); the box needs at
  // least that.  Unit 1 kHz (the study is continuous): k = 1 fails (contact lost), the bisection
  // brackets f_min between two rates, and every corner passes at f_min and one fails just below.
  const std::string s = study("\n[requirements]\nmu_available = 0.4\ncontact_kept = true\nyield = 0.5\n"
                              "confidence = 0.9\n");
  std::string err;
  ASSERT_EQ(run("margin " + s + " --only control_rate -j 2 --evaluations 0 --json " + path("r.json") +
                    " --markdown " + path("r.md"),
                &err),
            0)
      << err; // a continuous-time study: exit 0 whatever the rate margin
  EXPECT_NE(err.find("margin: control period, deterministic, k = 1"), std::string::npos) << err;
  const auto j = nlohmann::json::parse(slurp(path("r.json")));
  ASSERT_FALSE(j["control_period"].is_null());
  EXPECT_TRUE(j["parameters"].is_null());
  EXPECT_TRUE(j["delay"].is_null());
  EXPECT_EQ(j["control_period"]["unit_rate_hz"].get<double>(), 1000.0);
  const auto& det = j["control_period"]["deterministic"];
  const double f_min = det["f_min_hz"].get<double>(), f_fail = det["f_fail_hz"].get<double>();
  EXPECT_GE(f_min, 2000.0);
  EXPECT_LE(f_min, 8000.0);
  EXPECT_LT(f_fail, f_min);
  EXPECT_GE(f_fail, 0.75 * f_min * (1.0 - 1e-12)); // tolerance 0.25 of [margin]
  EXPECT_EQ(det["bracket"]["steps"][0]["k"].get<double>(), 1.0);
  EXPECT_FALSE(det["bracket"]["steps"][0]["pass"].get<bool>());
  EXPECT_NE(j["headline"].get<std::string>().find("f_min = "), std::string::npos) << j["headline"];
  EXPECT_NE(slurp(path("r.md")).find("control rate"), std::string::npos);
  // Issue #29: the rate axis is scanned before it is bisected; here the answer changes once (too
  // slow below f_min), more rate is never worse, and the nominal robot's own minimum rate is
  // given, one simulation per level.
  ASSERT_EQ(det["changes"].size(), 1u) << det["changes"];
  EXPECT_EQ(det["changes"][0]["fails"], "below");
  EXPECT_EQ(det["changes"][0]["f_pass_hz"].get<double>(), f_min);
  EXPECT_FALSE(det["faster_fails"].get<bool>());
  ASSERT_EQ(j["control_period"]["smaller_boxes"].size(), 1u);
  const auto& nominal = j["control_period"]["smaller_boxes"][0];
  EXPECT_EQ(nominal["box_scale"].get<double>(), 0.0);
  EXPECT_GT(nominal["deterministic"]["f_min_hz"].get<double>(), 0.0);
  for (const auto& level : nominal["deterministic"]["levels"])
    EXPECT_EQ(level["evaluations"].get<int>(), 1);
  EXPECT_NE(j["headline"].get<std::string>().find("the nominal robot: f_min = "), std::string::npos)
      << j["headline"];
  // The probabilistic margin (yield 0.5) asks less than the worst case of the corners: its f_min
  // is not above the deterministic one.
  EXPECT_LE(j["control_period"]["probabilistic"]["f_min_hz"].get<double>(), f_min * (1.0 + 1e-12));

  // A requirement the box breaks in continuous time (mu <= 0.2; its corners need 0.33): the
  // continuous-time limit is checked first and no rate is bisected.
  const std::string tight = study("\n[requirements]\nmu_available = 0.2\n");
  ASSERT_EQ(run("margin " + tight + " --only control_rate -q --evaluations 0 --json " + path("t.json") +
                    " --markdown " + path("t.md"),
                &err),
            0)
      << err;
  const auto t = nlohmann::json::parse(slurp(path("t.json")));
  EXPECT_TRUE(t["control_period"]["deterministic"]["fails_in_continuous_time"].get<bool>());
  EXPECT_EQ(t["control_period"]["deterministic"]["levels"].size(), 1u);
  EXPECT_EQ(t["control_period"]["deterministic"]["binding_requirement"], "mu_required");
  EXPECT_NE(t["headline"].get<std::string>().find("continuous-time law"), std::string::npos) << t["headline"];
  EXPECT_FALSE(j["control_period"]["deterministic"]["fails_in_continuous_time"].get<bool>());
  // The nominal robot needs 0.24 too: it fails in continuous time as well, and says so.
  ASSERT_EQ(t["control_period"]["smaller_boxes"].size(), 1u);
  EXPECT_TRUE(
      t["control_period"]["smaller_boxes"][0]["deterministic"]["fails_in_continuous_time"].get<bool>());
  // mu <= 0.3: the box's corners need 0.33, the nominal robot 0.24, so k*_det of the parameter
  // axis lies in (0, 1) and the study's box has no rate; its minimum rate is given at k*_det.
  const std::string mid = study("\n[requirements]\nmu_available = 0.3\n");
  ASSERT_EQ(run("margin " + mid + " --only parameters,control_rate -q --evaluations 0 --json " +
                    path("k.json") + " --markdown " + path("k.md"),
                &err),
            1)
      << err;
  const auto k = nlohmann::json::parse(slurp(path("k.json")));
  const double k_star = k["parameters"]["deterministic"]["k_star"].get<double>();
  EXPECT_GT(k_star, 0.0);
  EXPECT_LT(k_star, 1.0);
  EXPECT_TRUE(k["control_period"]["deterministic"]["fails_in_continuous_time"].get<bool>());
  const auto& boxes = k["control_period"]["smaller_boxes"];
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0]["box_scale"].get<double>(), k_star);
  EXPECT_FALSE(boxes[0]["deterministic"]["fails_in_continuous_time"].get<bool>());
  EXPECT_GT(boxes[0]["deterministic"]["f_min_hz"].get<double>(), 0.0);
  EXPECT_EQ(boxes[1]["box_scale"].get<double>(), 0.0);
  EXPECT_NE(k["headline"].get<std::string>().find("the box at k*_det = "), std::string::npos)
      << k["headline"];

  // At 5 kHz with a delay of 0.5 periods: the delay axis starts at the study's delay.
  const std::string sd = study("\n[requirements]\nmu_available = 0.4\ncontact_kept = true\n"
                               "[implementation]\ncontrol_rate = 5000\ndelay = 0.5\n");
  ASSERT_EQ(run("margin " + sd + " --only delay -q --evaluations 0 --json " + path("d.json") +
                    " --markdown " + path("d.md"),
                &err),
            0)
      << err;
  const auto d = nlohmann::json::parse(slurp(path("d.json")));
  const auto& dd = d["delay"]["deterministic"];
  EXPECT_EQ(dd["bracket"]["steps"][0]["k"].get<double>(), 0.5);
  EXPECT_TRUE(dd["bracket"]["steps"][0]["pass"].get<bool>());
  EXPECT_GE(dd["delay_max_periods"].get<double>(), 0.5);
  EXPECT_LT(dd["delay_max_periods"].get<double>(), 10.0);
  // A delay the box does not survive: exit 1 (the study's own implementation fails).
  const double fails_at = dd["bracket"]["k_fail"].get<double>();
  std::string late = slurp(sd);
  late.replace(late.find("delay = 0.5"), 11, "delay = " + std::to_string(std::min(10.0, 1.5 * fails_at)));
  std::ofstream(path("late.toml"), std::ios::binary) << late;
  EXPECT_EQ(run("margin " + path("late.toml") + " --only delay -q --evaluations 0 --json " + path("e.json") +
                    " --markdown " + path("e.md"),
                &err),
            1)
      << err;
  // A delay axis without a control rate is refused with the reason, nothing written.
  const std::string continuous = study("\n[requirements]\nmu_available = 0.4\n"); // study() reuses its path
  EXPECT_EQ(run("margin " + continuous + " --only delay -q --json " + path("f.json") + " --markdown " +
                    path("f.md"),
                &err),
            2);
  EXPECT_NE(err.find("implementation.control_rate"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("f.json")));
}

} // namespace
} // namespace bipedmc::margin
