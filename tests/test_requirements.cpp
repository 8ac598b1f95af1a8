// [requirements]: per-sample pass/fail against hand-computed answers, the three verdicts of
// the yield with their Clopper-Pearson bounds, the stored /requirements table and the exit
// statuses of `campaign` and `report` (0 pass, 1 fail, 4 inconclusive).
#include <cmath>
#include <limits>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include "campaign/campaign_data.hpp"
#include "report/report_json.hpp"
#include "report/robustness_report.hpp"
#include "requirements/requirements.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A sample that completed the DSP with every metric in a harmless place.
SampleMetrics good_sample() {
  SampleMetrics m;
  m.status = SimStatus::kOk;
  m.values.fill(0.0);
  for (int i = 0; i < kNumCoords; ++i) {
    m.at(kMaxAbsE, i) = 1e-5;
    m.at(kNuRealized, i) = 0.5;
    m.at(kAlphaMargin, i) = 2.0;
  }
  m.at(kMuRequired) = 0.2;
  m.at(kMinNormalForce, 0) = 50.0;
  m.at(kMinNormalForce, 1) = 40.0;
  for (int j = 0; j < kNumActuators; ++j)
    m.at(kPeakTau, j) = 10.0 * j;
  return m;
}

RequirementsConfig every_requirement() {
  RequirementsConfig r;
  r.max_abs_e = Vec3(1e-4, 0.0, 0.0);         // x_h absolute
  r.max_abs_e_fraction = Vec3(0.0, 0.5, 0.0); // y_h: half of 2 eps / (e Lambda)
  r.mu_available = 0.3;
  r.min_normal_force = 20.0;
  r.peak_tau(2) = 25.0; // rear hip
  r.nu_below_one = r.alpha_margin = r.contact_kept = true;
  return r;
}

TEST(Requirements, TheListNamesEachGivenRequirementWithItsBound) {
  const ControllerConfig c;
  EXPECT_TRUE(requirement_list(RequirementsConfig{}, c).empty());
  EXPECT_FALSE(has_requirements(RequirementsConfig{}));
  const std::vector<Requirement> list = requirement_list(every_requirement(), c);
  std::vector<std::string> names;
  for (const Requirement& q : list)
    names.push_back(q.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"max_abs_e_x_h", "max_abs_e_y_h", "mu_required", "min_normal_force",
                                      "peak_tau_rear_hip", "nu_below_one", "alpha_margin", "contact_kept"}));
  EXPECT_EQ(list[0].limit, 1e-4);
  // 0.5 * 2 * 0.02 / (e * 30) = 2.4525e-4 m with the default gains.
  EXPECT_DOUBLE_EQ(list[1].limit, 0.5 * 2.0 * c.epsilon[1] / (std::exp(1.0) * c.Lambda[1]));
  EXPECT_NEAR(list[1].limit, 2.4525e-4, 1e-8);
  // Both forms on one coordinate: the smaller bound.
  RequirementsConfig both;
  both.max_abs_e = Vec3(1e-3, 0.0, 0.0);
  both.max_abs_e_fraction = Vec3(0.5, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(requirement_list(both, c).at(0).limit, 0.5 * boundary_layer_bound(c, 0));
  both.max_abs_e = Vec3(1e-5, 0.0, 0.0);
  EXPECT_EQ(requirement_list(both, c).at(0).limit, 1e-5);
}

TEST(Requirements, EachRequirementPassesAndFailsWhereHandComputed) {
  const std::vector<Requirement> list = requirement_list(every_requirement(), ControllerConfig{});
  const auto verdicts = [&list](const SampleMetrics& m) {
    std::string out;
    for (const Requirement& q : list)
      out += meets(q, m) ? '1' : '0';
    return out;
  };
  SampleMetrics m = good_sample();
  EXPECT_EQ(verdicts(m), "11111111");
  // Bounds are inclusive (<= and >=), the next double beyond fails.
  m.at(kMaxAbsE, 0) = 1e-4;
  EXPECT_EQ(verdicts(m), "11111111");
  m.at(kMaxAbsE, 0) = std::nextafter(1e-4, 1.0);
  EXPECT_EQ(verdicts(m), "01111111");
  m = good_sample();
  m.at(kMaxAbsE, 1) = 3e-4; // above 2.45e-4
  m.at(kMuRequired) = 0.3;  // exactly the available mu: met
  EXPECT_EQ(verdicts(m), "10111111");
  m.at(kMuRequired) = kInf;        // contact lost
  m.at(kMinNormalForce, 1) = 19.9; // the front foot alone
  EXPECT_EQ(verdicts(m), "10001111");
  m = good_sample();
  m.at(kPeakTau, 2) = 25.5;
  m.at(kNuRealized, 2) = 1.0; // nu < 1 strictly
  m.at(kAlphaMargin, 1) = 0.99;
  EXPECT_EQ(verdicts(m), "11110001");
  m = good_sample();
  m.at(kMuRequired) = kNaN; // a NaN metric fails
  EXPECT_EQ(verdicts(m), "11011111");
  // A failure breaks the requirements it belongs to, whatever the values up to it say: a lost
  // contact the friction, normal-force and contact ones, a slip the friction one; the others are
  // judged on the values up to the failure.
  m = good_sample();
  m.status = SimStatus::kContactLost;
  EXPECT_EQ(verdicts(m), "11001110");
  m.status = SimStatus::kSlip;
  EXPECT_EQ(verdicts(m), "11011111");
  m.at(kMaxAbsE, 0) = 2e-4; // broken before the slip: broken
  EXPECT_EQ(verdicts(m), "01011111");
  for (SimStatus s : {SimStatus::kIntegrationFailed, SimStatus::kSingular, SimStatus::kUnreachable,
                      SimStatus::kNumerical, SimStatus::kDesignInfeasible, SimStatus::kDesignUnreachable}) {
    m = good_sample();
    m.status = s; // no whole DSP and no failure to attribute, or no controller: nothing is met
    EXPECT_EQ(verdicts(m), "00000000") << to_string(s);
  }
  for (const Requirement& q : list) {
    EXPECT_FALSE(breaks_by_failure(q, SimStatus::kOk)) << q.name;
    EXPECT_EQ(breaks_by_failure(q, SimStatus::kSlip), q.kind == RequirementKind::kMu) << q.name;
  }
}

TEST(Requirements, TheVerdictIsPassFailOrInconclusiveByTheClopperPearsonInterval) {
  // 1000 of 1000: lo = 0.025^(1/1000) = 0.996318 >= 0.99.
  YieldVerdict v = decide_yield(1000, 1000, 0.99, 0.95);
  EXPECT_EQ(v.verdict, Verdict::kPass);
  EXPECT_NEAR(v.lo, std::pow(0.025, 1.0 / 1000.0), 1e-12);
  EXPECT_EQ(v.more_samples, 0);
  // 0 of 10: hi = 1 - 0.025^(1/10) = 0.30850 < 0.5.
  v = decide_yield(0, 10, 0.5, 0.95);
  EXPECT_EQ(v.verdict, Verdict::kFail);
  EXPECT_NEAR(v.hi, 0.30850, 1e-5);
  // 5 of 10: (0.18709, 0.81291) straddles 0.5, and a yield equal to the target never decides.
  v = decide_yield(5, 10, 0.5, 0.95);
  EXPECT_EQ(v.verdict, Verdict::kInconclusive);
  EXPECT_NEAR(v.lo, 0.18709, 1e-5);
  EXPECT_EQ(v.more_samples, -1);
  // 4 of 4 against 0.5: lo = 0.025^(1/4) = 0.3976 < 0.5; at yield 1, n samples decide when
  // 0.025^(1/n) >= 0.5, i.e. n >= ln 0.025 / ln 0.5 = 5.32: 6 samples, 2 more.
  v = decide_yield(4, 4, 0.5, 0.95);
  EXPECT_EQ(v.verdict, Verdict::kInconclusive);
  EXPECT_EQ(v.more_samples, 2);
  // 995 of 1000 against 0.99: inconclusive; the count is the first n that decides at 0.995.
  v = decide_yield(995, 1000, 0.99, 0.95);
  ASSERT_EQ(v.verdict, Verdict::kInconclusive);
  ASSERT_GT(v.more_samples, 0);
  const long n = 1000 + v.more_samples;
  EXPECT_GE(stats::clopper_pearson(std::lround(0.995 * n), n).lo, 0.99);
  EXPECT_LT(stats::clopper_pearson(std::lround(0.995 * (n - 1)), n - 1).lo, 0.99);
  // No sample: inconclusive, nothing to extrapolate.
  v = decide_yield(0, 0, 0.9, 0.95);
  EXPECT_EQ(v.verdict, Verdict::kInconclusive);
  EXPECT_EQ(v.more_samples, -1);
  EXPECT_EQ(verdict_exit_status(Verdict::kPass), 0);
  EXPECT_EQ(verdict_exit_status(Verdict::kFail), 1);
  EXPECT_EQ(verdict_exit_status(Verdict::kInconclusive), 4);
}

/// A synthetic campaign of 6 samples in memory.
CampaignData synthetic_campaign() {
  CampaignData d;
  d.n = 6;
  d.metric_layout = metric_layout();
  d.study.requirements.mu_available = 0.3;
  d.study.requirements.min_normal_force = 20.0;
  d.study.requirements.contact_kept = true;
  d.study.requirements.yield = 0.1;
  d.study.requirements.confidence = 0.95;
  std::vector<SampleMetrics> rows(6, good_sample());
  rows[1].at(kMuRequired) = 0.31;           // mu fails
  rows[2].at(kMinNormalForce, 0) = 5.0;     // force fails
  rows[3].status = SimStatus::kContactLost; // contact fails, mu and the normal force too
  rows[3].at(kMuRequired) = kInf;
  rows[4].status = SimStatus::kSlip; // mu fails (its value up to the slip says nothing)
  d.status = {0,
              0,
              0,
              static_cast<std::int64_t>(SimStatus::kContactLost),
              static_cast<std::int64_t>(SimStatus::kSlip),
              kStatusPending}; // 5 pending
  for (int m = 0; m < kNumMetrics; ++m) {
    for (long i = 0; i < d.n; ++i)
      for (int c = 0; c < kMetrics[m].cols; ++c)
        d.metric[static_cast<size_t>(m)].push_back(
            rows[static_cast<size_t>(i)].at(static_cast<Metric>(m), c));
  }
  return d;
}

TEST(Requirements, ASyntheticCampaignGivesTheHandComputedTable) {
  const RequirementResults r = evaluate_requirements(synthetic_campaign());
  ASSERT_EQ(r.list.size(), 3u); // mu_required, min_normal_force, contact_kept
  // The slip is attributed to friction alone, the lost contact to all three: the requirements'
  // yields differ, and mu_required binds.
  EXPECT_EQ(r.pass, (std::vector<std::int64_t>{1, 1, 1, //
                                               0, 1, 1, //
                                               1, 0, 1, //
                                               0, 0, 0, //
                                               0, 1, 1, //
                                               -1, -1, -1}));
  EXPECT_EQ(r.all, (std::vector<std::int64_t>{1, 0, 0, 0, 0, -1}));
  EXPECT_EQ(r.met, (std::vector<long>{2, 3, 4}));
  EXPECT_EQ(r.design_failures, 0);
  EXPECT_EQ(r.done, 5);
  EXPECT_EQ(r.all_met, 1);
  ASSERT_TRUE(r.has_target);
  // 1 of 5 against 0.1: CP (0.00505, 0.71642) straddles it.
  EXPECT_EQ(r.verdict.verdict, Verdict::kInconclusive);
  EXPECT_NEAR(r.verdict.lo, 0.0050508, 1e-6);
}

class RequirementsCli : public CampaignTest {
protected:
  /// A 4-sample campaign of the paper study with [requirements] `reqs` (key, value pairs).
  Outcome campaign(const std::string& name, const std::vector<std::pair<std::string, std::string>>& reqs) {
    std::string text = paper_text();
    for (const auto& [k, v] : reqs)
      text = with_key(text, "requirements", k, v);
    const std::string out = path(name + ".h5");
    return run({"campaign", study_file("req_" + name, text), "--samples", "4", "--quiet", "--no-search",
                "--out", out});
  }
};

TEST_F(RequirementsCli, CampaignAndReportExitWithTheVerdict) {
  // 4 of 4 met: lo = 0.025^(1/4) = 0.398 -> pass at 0.3, inconclusive at 0.5; 0 of 4: hi = 0.602 -> fail at
  // 0.9.
  struct Case {
    const char* name;
    const char* mu;
    const char* yield;
    int code;
    const char* verdict;
  };
  for (const Case& c :
       {Case{"pass", "1.0", "0.3", 0, "pass"}, Case{"inconclusive", "1.0", "0.5", 4, "inconclusive"},
        Case{"fail", "0.01", "0.9", 1, "fail"}}) {
    SCOPED_TRACE(c.name);
    const Outcome o = campaign(
        c.name,
        {{"mu_available", c.mu}, {"yield", c.yield}, {"confidence", "0.95"}, {"contact_kept", "true"}});
    EXPECT_EQ(o.exit_code, c.code) << o.all();
    EXPECT_NE(o.out.find(std::string("verdict         ") + c.verdict), std::string::npos) << o.out;
    const std::string file = path(std::string(c.name) + ".h5");
    const Outcome rep = run({"report", file});
    EXPECT_EQ(rep.exit_code, c.code) << rep.all();
    EXPECT_NE(rep.out.find(std::string("## Verdict: ") + c.verdict), std::string::npos) << rep.out;

    // The stored table is meets() of the stored metrics, with the names.
    const CampaignData d = load_campaign(file);
    H5File f = H5File::open(file, H5File::Access::kReadOnly);
    const H5Dataset pass = f.root().open_dataset("requirements/pass");
    EXPECT_EQ(pass.read_strings_attribute("columns"),
              (std::vector<std::string>{"mu_required", "contact_kept"}));
    const std::vector<std::int64_t> stored = pass.read_ints().values;
    const std::vector<Requirement> list = requirement_list(d.study.requirements, d.study.controller);
    ASSERT_EQ(stored.size(), 4u * list.size());
    for (long i = 0; i < 4; ++i)
      for (size_t q = 0; q < list.size(); ++q)
        EXPECT_EQ(stored[static_cast<size_t>(i) * list.size() + q],
                  meets(list[q], d.sample_metrics(i)) ? 1 : 0);
    EXPECT_EQ(f.root().open_group("requirements").read_string_attribute("verdict"), c.verdict);
  }
}

TEST_F(RequirementsCli, RequirementsWithoutAYieldKeepTheOldExitStatusAndAYieldNeedsARequirement) {
  const Outcome o = campaign("no_target", {{"mu_available", "0.01"}});
  EXPECT_EQ(o.exit_code, 0) << o.all(); // every sample ok: no verdict, the old status
  EXPECT_NE(o.out.find("requirements    0 of 4 samples meet all 1 requirements"), std::string::npos) << o.out;
  const Outcome bad = campaign("yield_alone", {{"yield", "0.9"}, {"confidence", "0.95"}});
  EXPECT_EQ(bad.exit_code, 2) << bad.all();
  EXPECT_NE(bad.err.find("requirements.yield"), std::string::npos) << bad.err;
}

TEST_F(RequirementsCli, MergeOfShardsStoresTheRequirementsAndExitsWithTheVerdictAsTheCampaign) {
  // 0 of 20 samples meet mu <= 0.01: fail at yield 0.9, as the unsharded campaign says (20
  // samples: three blocks of 8, so that each shard alone is incomplete).
  std::string text = paper_text();
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"mu_available", "0.01"}, {"yield", "0.9"}, {"confidence", "0.95"}})
    text = with_key(text, "requirements", k, v);
  const std::string study = study_file("req_merge", text);
  std::vector<std::string> merge = {"merge", path("merged.h5")};
  for (const char* shard : {"0/2", "1/2"}) {
    const std::string out = path(std::string("shard") + shard[0] + ".h5");
    const Outcome o =
        run({"campaign", study, "--samples", "20", "--quiet", "--no-search", "--shard", shard, "--out", out});
    EXPECT_EQ(o.exit_code, 0) << o.all(); // a shard is not complete: no verdict yet
    EXPECT_EQ(o.out.find("verdict"), std::string::npos) << o.out;
    merge.push_back(out);
  }
  merge.push_back("--no-search");
  const Outcome m = run(merge);
  EXPECT_EQ(m.exit_code, 1) << m.all();
  EXPECT_NE(m.out.find("verdict         fail"), std::string::npos) << m.out;
  H5File f = H5File::open(path("merged.h5"), H5File::Access::kReadOnly);
  EXPECT_EQ(f.root().open_group("requirements").read_string_attribute("verdict"), "fail");
  const Outcome whole =
      run({"campaign", study, "--samples", "20", "--quiet", "--no-search", "--out", path("whole.h5")});
  EXPECT_EQ(whole.exit_code, 1) << whole.all();
  const H5Dataset merged = f.root().open_dataset("requirements/pass");
  H5File g = H5File::open(path("whole.h5"), H5File::Access::kReadOnly);
  EXPECT_EQ(merged.read_ints().values, g.root().open_dataset("requirements/pass").read_ints().values);
}

TEST_F(RequirementsCli, AStudyWithoutRequirementsStoresNone) {
  const Outcome o = campaign("none", {});
  EXPECT_EQ(o.exit_code, 0) << o.all();
  EXPECT_FALSE(CampaignFile::open_read(path("none.h5")).has_group("requirements"));
  EXPECT_EQ(o.out.find("requirements"), std::string::npos) << o.out;
}

} // namespace
} // namespace bipedmc
