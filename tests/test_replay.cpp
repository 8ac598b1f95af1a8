// Replay from the campaign file itself: `simulate --from FILE --sample i` and `--worst NAME`
// read the study, seed and N from the file and reproduce the stored row bit for bit; the
// replay file says which point it is; `simulate STUDY --sample i` of an N-dependent design
// without --samples is refused.
#include <cstring>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include "campaign/campaign_data.hpp"

namespace bipedmc {
namespace {

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// max over the rows of |column c| of a trajectory dataset.
double column_max_abs(const H5Array<double>& a, size_t c) {
  double mx = 0.0;
  for (size_t k = 0; k < a.rows(); ++k)
    mx = std::max(mx, std::abs(a(k, c)));
  return mx;
}

class Replay : public CampaignTest {};

TEST_F(Replay, FromTheCampaignFileASampleAndAWorstPointReplayBitForBit) {
  // LHS with a seed and an N other than the study's: the file alone says which plant sample i is.
  std::string text = paper_text();
  text = with_key(text, "uncertainty", "p_error", "[1e-4, 1e-4, 2e-4]");
  text = with_key(text, "campaign", "worst_case_starts", "1");
  text = with_key(text, "campaign", "worst_case_evaluations", "4");
  const std::string study = study_file("replay_from", text);
  const std::string campaign = path("c.h5");
  const Outcome c = run({"campaign", study, "--samples", "6", "--seed", "11", "--quiet", "--out", campaign});
  ASSERT_TRUE(c.exit_code == 0 || c.exit_code == 1) << c.all(); // 1: a sample lost contact
  const CampaignData d = load_campaign(campaign);
  long i = -1; // the last sample that ended ok
  for (long k = 0; k < d.n; ++k)
    if (d.status[static_cast<size_t>(k)] == 0) i = k;
  ASSERT_GE(i, 1) << "no ok sample to replay";
  const std::string sim = path("replay.h5");
  const Outcome o = run({"simulate", "--from", campaign, "--sample", std::to_string(i), "--out", sim});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  {
    const H5File f = H5File::open(sim);
    const H5Group root = f.root();
    EXPECT_EQ(root.read_int_attribute("replay_sample"), i);
    EXPECT_EQ(root.read_int_attribute("replay_samples"), 6);
    EXPECT_EQ(root.read_string_attribute("replay_seed"), "11");
    EXPECT_EQ(root.read_string_attribute("replay_study_hash"), d.id.study_hash);
    EXPECT_EQ(root.read_string_attribute("replay_of"), campaign);
    const std::vector<double> values = root.read_doubles_attribute("replay_values");
    const auto row = d.sample(i);
    ASSERT_EQ(values.size(), row.size());
    for (size_t k = 0; k < row.size(); ++k)
      EXPECT_EQ(bits(values[k]), bits(row[k])) << kSampledNames[k];
    const H5Array<double> e = root.read_doubles("trajectory/e");
    for (size_t col = 0; col < 3; ++col)
      EXPECT_EQ(bits(column_max_abs(e, col)), bits(d.at(kMaxAbsE, i, static_cast<int>(col)))) << col;
    const H5Array<double> tau = root.read_doubles("trajectory/tau");
    for (size_t j = 0; j < 6; ++j)
      EXPECT_EQ(bits(column_max_abs(tau, j)), bits(d.at(kPeakTau, i, static_cast<int>(j)))) << j;
  }

  // The stored worst point of an objective: the best run's point and metrics.
  ASSERT_TRUE(d.worst_case.has_value());
  const WorstCaseObjective* mu = nullptr;
  for (const WorstCaseObjective& obj : d.worst_case->objectives)
    if (obj.name == "peak_tau") mu = &obj;
  ASSERT_NE(mu, nullptr);
  ASSERT_FALSE(mu->runs.empty());
  const WorstCaseRun& best = mu->runs.front();
  const std::string worst = path("worst.h5");
  const Outcome w = run({"simulate", "--from", campaign, "--worst", "peak_tau", "--out", worst});
  ASSERT_TRUE(w.exit_code == 0 || w.exit_code == 1) << w.all();
  {
    const H5File f = H5File::open(worst);
    const H5Array<double> tau = f.root().read_doubles("trajectory/tau");
    for (size_t j = 0; j < 6; ++j)
      EXPECT_EQ(bits(column_max_abs(tau, j)), bits(best.best_metrics.at(kPeakTau, static_cast<int>(j)))) << j;
    EXPECT_EQ(f.root().read_string_attribute("replay_worst"), "peak_tau");
  }
  // --write-study (issue #29): the point as a study file; `simulate` of it is the same run.
  const std::string point = path("point.toml"), rerun = path("point.h5");
  const Outcome ws =
      run({"simulate", "--from", campaign, "--worst", "peak_tau", "--out", worst, "--write-study", point});
  ASSERT_TRUE(ws.exit_code == 0 || ws.exit_code == 1) << ws.all();
  EXPECT_NE(ws.out.find("runs this point"), std::string::npos) << ws.out;
  const Outcome pr = run({"simulate", point, "--out", rerun});
  ASSERT_EQ(pr.exit_code, ws.exit_code) << pr.all();
  {
    const H5Array<double> a = H5File::open(worst).root().read_doubles("trajectory/tau");
    const H5Array<double> b = H5File::open(rerun).root().read_doubles("trajectory/tau");
    ASSERT_EQ(a.values.size(), b.values.size());
    for (size_t k = 0; k < a.values.size(); ++k)
      ASSERT_EQ(bits(a.values[k]), bits(b.values[k])) << k;
  }
  EXPECT_EQ(run({"simulate", study, "--write-study", point}).exit_code, 2); // needs --from
  const Outcome unknown = run({"simulate", "--from", campaign, "--worst", "nonsense", "--out", worst});
  EXPECT_EQ(unknown.exit_code, 2) << unknown.all();
  EXPECT_NE(unknown.err.find("stored: tracking_ratio"), std::string::npos) << unknown.err;

  // The old form: an LHS sample without --samples is refused, with --samples it is the same row.
  const Outcome refused =
      run({"simulate", study, "--sample", std::to_string(i), "--seed", "11", "--out", worst});
  EXPECT_EQ(refused.exit_code, 2) << refused.all();
  EXPECT_NE(refused.err.find("needs --samples N"), std::string::npos) << refused.err;
  const std::string old_form = path("old_form.h5");
  const Outcome again = run({"simulate", study, "--sample", std::to_string(i), "--samples", "6", "--seed",
                             "11", "--out", old_form});
  ASSERT_EQ(again.exit_code, 0) << again.all();
  const H5Array<double> e1 = H5File::open(sim).root().read_doubles("trajectory/e");
  const H5Array<double> e2 = H5File::open(old_form).root().read_doubles("trajectory/e");
  ASSERT_EQ(e1.values.size(), e2.values.size());
  for (size_t k = 0; k < e1.values.size(); ++k)
    ASSERT_EQ(bits(e1.values[k]), bits(e2.values[k])) << k;
}

TEST_F(Replay, APointOfASymmetricBoxIsWrittenAsAStudyAndRunsAgainBitForBit) {
  // Issue #29: the errors of a symmetric box's sample change sign within a group; --write-study
  // writes them signed link by link, and `simulate POINT.toml` is the same run.
  const std::string study =
      study_file("symmetric", with_key(paper_text(), "uncertainty", "side", "\"symmetric\""));
  const std::string campaign = path("sym.h5");
  const Outcome c = run({"campaign", study, "--samples", "4", "--seed", "5", "--quiet", "--out", campaign});
  ASSERT_TRUE(c.exit_code == 0 || c.exit_code == 1) << c.all();
  const CampaignData d = load_campaign(campaign);
  const auto row = d.sample(0);
  bool mixed = false; // some group with errors of both signs
  for (int g = 0; g < 4; ++g) {
    bool pos = false, neg = false;
    for (int j = 0; j < kNumLinks; ++j) {
      pos = pos || row[static_cast<size_t>(5 * g + j)] > 0.0;
      neg = neg || row[static_cast<size_t>(5 * g + j)] < 0.0;
    }
    mixed = mixed || (pos && neg);
  }
  ASSERT_TRUE(mixed) << "sample 0 of the symmetric box has one sign per group: no test";
  const std::string sim = path("sym_replay.h5"), point = path("sym_point.toml"), rerun = path("sym_point.h5");
  const Outcome ws =
      run({"simulate", "--from", campaign, "--sample", "0", "--out", sim, "--write-study", point});
  ASSERT_TRUE(ws.exit_code == 0 || ws.exit_code == 1) << ws.all();
  const Outcome pr = run({"simulate", point, "--out", rerun});
  ASSERT_EQ(pr.exit_code, ws.exit_code) << pr.all();
  const H5Array<double> a = H5File::open(sim).root().read_doubles("trajectory/tau");
  const H5Array<double> b = H5File::open(rerun).root().read_doubles("trajectory/tau");
  ASSERT_EQ(a.values.size(), b.values.size());
  for (size_t k = 0; k < a.values.size(); ++k)
    ASSERT_EQ(bits(a.values[k]), bits(b.values[k])) << k;
}

} // namespace
} // namespace bipedmc
