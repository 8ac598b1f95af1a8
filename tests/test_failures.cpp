// Honest statistics under failure (issue #27; src/campaign/README.md, "Failures"): slips and
// lost contacts are censored observations counted where they belong, the worst-case search sees
// the uncensored value, trajectories end at the failure, design failures are counted apart.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "campaign_test_util.hpp"

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/sample_evaluation.hpp"
#include "io/hdf5_file.hpp"
#include "io/study_file.hpp"
#include "report/report_json.hpp"
#include "report/report_markdown.hpp"
#include "report/robustness_report.hpp"
#include "requirements/requirements.hpp"
#include "sim/biped_recorder.hpp"

namespace bipedmc {
namespace {

/// studies/paper.toml as it is (its search: 3 starts of 200 simulations per objective) on a
/// ground of friction `ground_mu` (0: unlimited), with mu_limit `mu_limit`.
std::string paper_on_ground(double ground_mu, double mu_limit) {
  std::string t = with_key(slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml"), "campaign",
                           "mu_limit", std::to_string(mu_limit));
  if (ground_mu > 0.0) t = with_key(t, "implementation", "ground_mu", std::to_string(ground_mu));
  return t;
}

const WorstCaseObjective& objective(const CampaignData& d, const std::string& name) {
  if (!d.worst_case) throw std::runtime_error(d.path + " holds no search");
  for (const WorstCaseObjective& o : d.worst_case->objectives)
    if (o.name == name) return o;
  throw std::runtime_error("no objective " + name);
}

class FailuresTest : public CampaignTest {};

// `bipedmc report` streams the file column by column from its header (issue #33, item 5): the
// report is the one of the loaded file, byte for byte, on a campaign of more than one block of
// rows with censored samples (slips), and on the committed campaign that varies an
// implementation factor (a coordinate read from /samples/implementation_factors).
TEST_F(FailuresTest, TheReportStreamedColumnByColumnIsTheReportOfTheLoadedFileByteForByte) {
  const long n = kSampleBlockRows + 808;
  const std::string slip = path("slip.h5");
  const Outcome o = run({"campaign", study_file("slip", paper_on_ground(0.28, 0.28)), "--samples",
                         std::to_string(n), "--quiet", "--no-search", "--out", slip});
  ASSERT_EQ(o.exit_code, 1) << o.all(); // samples slipped
  const std::string factors =
      (fs::path(BIPEDMC_SOURCE_DIR) / "results" / "implementation_factors" / "paper_rate_factor.h5").string();
  for (const std::string& file : {slip, factors}) {
    const CampaignData loaded = load_campaign(file), header = load_campaign_header(file);
    ASSERT_EQ(header.rows(), 0) << file; // nothing per sample in memory: analyze reads the columns
    const RobustnessReport a = analyze(loaded, {}), b = analyze(header, {});
    if (file == slip) {
      ASSERT_GT(a.friction.slip, 0u);
      ASSERT_GT(a.metrics[0].censored, 0u);
      ASSERT_TRUE(a.sensitivity[0].computed);
    } else {
      ASSERT_FALSE(loaded.factor_ids.empty());
      ASSERT_TRUE(a.sensitivity[0].computed);
    }
    EXPECT_EQ(report_json(a).dump(2), report_json(b).dump(2)) << file;
    EXPECT_EQ(report_markdown(a), report_markdown(b)) << file;
  }
}

TEST_F(FailuresTest, SlipsAreFrictionExceedancesAndTheSearchFindsTheSameWorstPointWithAndWithoutGroundMu) {
  // 0.28 is below what about 1 % of the paper's box needs at t = 0 (results: 20 of 2000).
  const long n = 400;
  const std::string slip = path("slip.h5"), sticky = path("sticky.h5");
  const Outcome a = run({"campaign", study_file("slip", paper_on_ground(0.28, 0.28)), "--samples",
                         std::to_string(n), "--quiet", "--out", slip});
  const Outcome b = run({"campaign", study_file("sticky", paper_on_ground(0.0, 0.28)), "--samples",
                         std::to_string(n), "--quiet", "--out", sticky});
  ASSERT_EQ(a.exit_code, 1) << a.all(); // samples failed
  ASSERT_EQ(b.exit_code, 0) << b.all();
  const CampaignData ds = load_campaign(slip), dn = load_campaign(sticky);
  const long slips = ds.counts.counts[static_cast<size_t>(SimStatus::kSlip)];
  ASSERT_GT(slips, 0) << "the ground must be too slippery for some samples";

  // The exceedance fraction counts every slip: at least slips / N.
  const RobustnessReport rs = analyze(ds, {}), rn = analyze(dn, {});
  EXPECT_GE(rs.mu_exceedance_rate.k, slips);
  EXPECT_EQ(rs.mu_exceedance_rate.n, n);
  // The same samples exceed 0.28 on the slippery ground (they slip) and on a sticky one (they need more).
  std::set<long> slipped, exceeded;
  for (long i = 0; i < n; ++i) {
    if (ds.status[static_cast<size_t>(i)] != 0) slipped.insert(i);
    if (dn.status[static_cast<size_t>(i)] != 0 || dn.at(kMuRequired, i) > 0.28) exceeded.insert(i);
  }
  EXPECT_EQ(slipped, exceeded);
  EXPECT_EQ(rs.mu_exceedance_rate.k, rn.mu_exceedance_rate.k);
  // Each slip's stored mu is the ratio at its slip row (> ground_mu), the row the series end at.
  for (long i : slipped) {
    EXPECT_GT(ds.at(kMuRequired, i), 0.28) << i;
    EXPECT_EQ(ds.at(kFailureTime, i), 0.0) << i; // these slip at the first row
  }

  // The search ranks by the need with the contact held: the same worst point, beyond ground_mu,
  // stored with the status slip on the slippery ground.
  const WorstCaseObjective &os = objective(ds, "mu_required"), &on = objective(dn, "mu_required");
  EXPECT_GT(os.searched_max, 0.28);
  EXPECT_GT(os.searched_max, rs.friction.mu_required_worst_completed);
  EXPECT_EQ(os.searched_max, on.searched_max);
  EXPECT_EQ(os.sampled_max, on.sampled_max);
  EXPECT_EQ(os.sampled_failures, slips);
  // The run of each objective reaching its searched maximum (campaign/worst_case_result.hpp).
  ASSERT_NE(best_run(os), nullptr);
  ASSERT_NE(best_run(on), nullptr);
  const WorstCaseRun &ws = *best_run(os), &wn = *best_run(on);
  EXPECT_EQ(ws.best, wn.best);
  EXPECT_EQ(ws.best_value, wn.best_value);
  EXPECT_EQ(ws.best_metrics.status, SimStatus::kSlip) << ws.best_message;
  EXPECT_EQ(wn.best_metrics.status, SimStatus::kOk);
  EXPECT_NE(ws.best_message.find("slip at the"), std::string::npos) << ws.best_message;
  EXPECT_EQ(ds.worst_case->held_evaluations, slips);
  EXPECT_EQ(dn.worst_case->held_evaluations, 0);

  // Every stored point has its status: the corners' are in the file, and the summary line
  // counts the corners, the held samples and the runs.
  ASSERT_TRUE(ds.worst_case->has_status);
  const H5File f = H5File::open(slip);
  ASSERT_TRUE(f.root().contains("worst_case/corners/status"));
  ASSERT_TRUE(f.root().contains("worst_case/corners/message"));
  ASSERT_TRUE(f.root().contains("worst_case/mu_required/best_status"));
  long simulations = static_cast<long>(ds.worst_case->corners.size()) + slips;
  for (const WorstCaseObjective& o : ds.worst_case->objectives)
    for (const WorstCaseRun& r : o.runs)
      simulations += r.evaluations;
  EXPECT_NE(a.out.find("(" + std::to_string(simulations) + " simulations in"), std::string::npos) << a.out;
  // No nan anywhere a person reads; the friction statistics name the slips.
  const std::string md = report_markdown(rs);
  EXPECT_EQ(a.out.find("nan"), std::string::npos) << a.out;
  EXPECT_EQ(md.find("nan"), std::string::npos);
  EXPECT_NE(md.find("slipped: they needed more than ground_mu = 0.28"), std::string::npos) << md;
  // The worst of each headline is a failure; its quantiles among the failures read "> v".
  for (const HeadlineSummary& m : rs.metrics) {
    EXPECT_EQ(m.censored, static_cast<size_t>(slips)) << m.headline->name;
    EXPECT_EQ(m.worst_status, SimStatus::kSlip) << m.headline->name;
  }
}

TEST_F(FailuresTest, ALostContactEndsTheTrajectoryAtTheRowThatShowsIt) {
  // The paper's controller at 1 kHz loses contact on every sample (results/implementation_1khz).
  const CampaignStudy study = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper_1khz.toml");
  const std::array<double, kNumSampled> v{};
  const SimulationResult ended = simulate_sample(study, study.uncertainty, v);
  const SimulationResult held =
      simulate_sample(study, study.uncertainty, v, nullptr, {}, AfterFailure::kHoldContact);
  ASSERT_EQ(ended.status, SimStatus::kContactLost) << ended.message;
  ASSERT_EQ(held.status, SimStatus::kContactLost);
  const Eigen::Index rows = ended.t.size();
  ASSERT_EQ(ended.failure_row, rows - 1);
  ASSERT_GT(held.t.size(), rows) << "the contact-held run goes on to the end of the DSP";
  // No row after the failure; every row before it has both feet loaded.
  for (Eigen::Index k = 0; k + 1 < rows; ++k) {
    EXPECT_GT(ended.grf_rear(k, 1), 0.0) << k;
    EXPECT_GT(ended.grf_front(k, 1), 0.0) << k;
  }
  EXPECT_LE(std::min(ended.grf_rear(rows - 1, 1), ended.grf_front(rows - 1, 1)), 0.0);
  // The same motion up to the failure, bit for bit.
  EXPECT_EQ(std::memcmp(ended.e.data(), held.e.data(), sizeof(double) * static_cast<size_t>(ended.e.size())),
            0);
  SimulationResult cut = held;
  truncate_rows(cut, static_cast<int>(rows));
  EXPECT_EQ(cut.grf_front, ended.grf_front);
  // The metrics are those of the rows up to the failure; the held run's go further.
  SampleMetrics m, mh;
  compute_metrics(ended, m);
  compute_metrics(held, mh);
  EXPECT_EQ(m.at(kMinNormalForce, 1), ended.grf_front.col(1).minCoeff());
  EXPECT_EQ(m.at(kFailureTime), ended.t[rows - 1]);
  EXPECT_EQ(mh.at(kFailureTime), ended.t[rows - 1]);
  EXPECT_LE(mh.at(kMinNormalForce, 1), m.at(kMinNormalForce, 1))
      << "the held run has every row of the ended one";
  // evaluate_point gives both from one simulation.
  const PointEvaluation e = evaluate_point(study, v);
  EXPECT_EQ(std::memcmp(e.metrics.values.data(), m.values.data(),
                        sizeof(double) * static_cast<size_t>(kMetrics[kWallTime].offset)),
            0);
  EXPECT_EQ(e.held.at(kMinNormalForce, 1), mh.at(kMinNormalForce, 1));

  // simulate (the study's own perturbation) prints the minimum normal force of the rows up to the
  // failure, and its file ends at the row that shows it.
  const std::string out = path("lost.h5");
  const Outcome o =
      run({"simulate", std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper_1khz.toml", "--out", out});
  ASSERT_EQ(o.exit_code, 1) << o.all();
  std::smatch match;
  ASSERT_TRUE(
      std::regex_search(o.out, match, std::regex("min normal \\[N\\]  rear ([-0-9.e]+), front ([-0-9.e]+)")))
      << o.out;
  EXPECT_NE(o.out.find("the series end at t = "), std::string::npos) << o.out;
  const H5File f = H5File::open(out);
  const H5Array<double> t = f.root().read_doubles("trajectory/t");
  const H5Array<double> rear = f.root().read_doubles("trajectory/grf_rear"),
                        front = f.root().read_doubles("trajectory/grf_front");
  const size_t n = t.rows();
  ASSERT_GT(n, 0u);
  double min_rear = rear(0, 1), min_front = front(0, 1);
  for (size_t k = 0; k < n; ++k) {
    min_rear = std::min(min_rear, rear(k, 1));
    min_front = std::min(min_front, front(k, 1));
    if (k + 1 < n) {
      EXPECT_TRUE(rear(k, 1) > 0.0 && front(k, 1) > 0.0) << "row " << k << " is before the failure";
    }
  }
  EXPECT_LE(std::min(rear(n - 1, 1), front(n - 1, 1)), 0.0) << "the last row shows the lost contact";
  EXPECT_EQ(f.root().read_double_attribute("failure_time"), t(n - 1, 0));
  EXPECT_NEAR(std::stod(match[1]), min_rear, 1e-3 * std::abs(min_rear));
  EXPECT_NEAR(std::stod(match[2]), min_front, 1e-3 * std::abs(min_front));
}

TEST_F(FailuresTest, DesignFailuresAreCountedApartAndASlipBreaksTheFrictionRequirementOnly) {
  // A symmetric box with alpha designed by (21): some estimates have no design (nu >= 1, or the
  // estimate cannot reach the reference); on a ground of 0.28 some of the others slip.
  std::string t = with_key(slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper_symmetric.toml"),
                           "implementation", "ground_mu", "0.28");
  t = with_key(t, "requirements", "mu_available", "0.28");
  t = with_key(t, "requirements", "max_abs_e_fraction", "[1.0, 1.0, 1.0]");
  const std::string out = path("symmetric.h5");
  const Outcome o = run({"campaign", study_file("symmetric_slip", t), "--samples", "300", "--quiet",
                         "--no-search", "--out", out});
  ASSERT_NE(o.exit_code, 2) << o.all();
  const CampaignData d = load_campaign(out);
  const long design = d.counts.design_failures();
  const long slips = d.counts.counts[static_cast<size_t>(SimStatus::kSlip)];
  ASSERT_GT(design, 0) << "the box must have design failures";
  ASSERT_GT(d.counts.counts[static_cast<size_t>(SimStatus::kDesignUnreachable)], 0)
      << "an estimate that cannot reach the reference is a design failure";
  ASSERT_GT(slips, 0) << "and closed-loop failures";
  const RobustnessReport r = analyze(d, {});
  EXPECT_EQ(r.design_failure_rate.k, design);
  EXPECT_EQ(r.design_failure_rate.n, 300);
  EXPECT_EQ(r.closed_loop_failure_rate.k, d.counts.closed_loop_failures());
  EXPECT_EQ(r.closed_loop_failure_rate.n, 300 - design);
  EXPECT_EQ(r.failure_rate.k, design + d.counts.closed_loop_failures());
  // The statistics are over the samples with a controller.
  for (const HeadlineSummary& m : r.metrics)
    EXPECT_EQ(m.censored, static_cast<size_t>(d.counts.closed_loop_failures())) << m.headline->name;
  EXPECT_EQ(r.mu_exceedance_rate.n, 300 - design);
  // The requirements: the slips break mu_required only, so tracking's yield is higher and mu binds.
  const RequirementResults& q = r.requirements;
  ASSERT_EQ(q.list.size(), 4u); // three tracking, mu
  EXPECT_EQ(q.design_failures, design);
  const long with_controller = 300 - design;
  long tracking_met = 0;
  for (long i = 0; i < d.n; ++i) {
    const SampleMetrics m = d.sample_metrics(i);
    if (m.status == SimStatus::kSlip) {
      EXPECT_FALSE(meets(q.list[3], m)) << "a slip breaks mu_required";
      // ... and is judged on tracking by its rows up to the slip.
      EXPECT_EQ(meets(q.list[0], m), m.at(kMaxAbsE, 0) <= q.list[0].limit);
    }
    tracking_met += meets(q.list[0], m);
  }
  EXPECT_EQ(q.met[0], tracking_met);
  EXPECT_LE(q.met[3], with_controller - slips);
  EXPECT_GT(q.met[0], q.met[3]);
  const std::string md = report_markdown(r);
  EXPECT_NE(md.find("| design | the offline design of (20)-(21) gives a controller | " +
                    std::to_string(with_controller) + "/300 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("gives no controller for"), std::string::npos);
  EXPECT_EQ(md.find("nan"), std::string::npos);
}

TEST_F(FailuresTest, CompareSaysNaWhereNoSampleEndedOkAndCountsTheFailuresInItsRates) {
  // The paper's gains at 1 kHz lose contact on every sample; the tuned set of
  // results/implementation_1khz keeps it: no metric has a pair, the failure rate falls (16 of 16
  // discordant pairs: McNemar p = 2^-15 < 0.01 / 11).
  const std::string src = BIPEDMC_SOURCE_DIR;
  const std::string base = path("base.h5"), cand = path("cand.h5"), json = path("cmp.json");
  ASSERT_EQ(run({"campaign", src + "/studies/paper_1khz.toml", "--samples", "16", "--quiet", "--no-search",
                 "--out", base})
                .exit_code,
            1);
  ASSERT_EQ(run({"campaign", src + "/results/implementation_1khz/paper_1khz_tuned.toml", "--samples", "16",
                 "--quiet", "--no-search", "--out", cand})
                .exit_code,
            0);
  const Outcome o = run({"compare", base, cand, "--json", json});
  EXPECT_EQ(o.exit_code, 0) << o.all(); // improved
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  for (const auto& [name, m] : j["metrics"].items()) {
    EXPECT_EQ(m["verdict"], "n/a") << name;
    EXPECT_EQ(m["pairs"], 0) << name;
  }
  EXPECT_EQ(j["rates"]["failure_rate"]["baseline"]["k"], 16);
  EXPECT_EQ(j["rates"]["mu_exceedance_rate"]["baseline"]["k"], 16) << "every failure is an exceedance";
  EXPECT_EQ(j["verdict"], "improved");
  EXPECT_EQ(o.out.find("| same |"), std::string::npos) << o.out;
}

TEST_F(FailuresTest, AStatusCodeOutsideTheTableIsRefusedNamingTheDatasetAndTheSample) {
  // A damaged /samples/status (issue #31's byte-flip variant set a status to 63744) is refused by
  // every reader with one line, never read as a class of its own.
  const std::string out = path("damaged.h5");
  const std::string study =
      study_file("paper8", slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml"));
  ASSERT_EQ(run({"campaign", study, "--samples", "8", "--quiet", "--no-search", "--out", out}).exit_code, 0);
  {
    H5File f = H5File::open(out, H5File::Access::kReadWrite);
    const std::int64_t bad = 63744;
    f.root().open_dataset("samples/status").write_rows(3, &bad, 1, 1);
    f.flush();
  }
  EXPECT_THROW(load_campaign(out), CampaignMismatch);
  EXPECT_THROW(load_campaign_header(out), CampaignMismatch);
  // A resume, too (it read the codes unchecked: a damaged one counted as done, never recomputed).
  const Outcome resume =
      run({"campaign", study, "--samples", "8", "--quiet", "--no-search", "--resume", "--out", out});
  EXPECT_EQ(resume.exit_code, 2) << resume.all();
  EXPECT_NE(resume.err.find("/samples/status: code 63744 of sample 3"), std::string::npos) << resume.err;
  for (const char* command : {"report", "search"}) {
    const Outcome o = run({command, out});
    EXPECT_EQ(o.exit_code, 2) << command << "\n" << o.all();
    EXPECT_NE(o.err.find("/samples/status: code 63744 of sample 3"), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  }
}

} // namespace
} // namespace bipedmc
