// `bipedmc report` reads, never simulates: the worst-case search is a phase of the campaign,
// stored as /worst_case.  A small campaign of studies/paper.toml with a real search (one start
// per objective, 80 simulations each, tolerances 1e-8): the stored search is the same for one
// and two threads and after a resume, the report of the stored search equals the report of a
// search run now, a file without a search is reported as such until `bipedmc search` adds it,
// and the loader gives report and compare the same data.
#include <nlohmann/json.hpp>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include "campaign/campaign_data.hpp"
#include "campaign/worst_case_phase.hpp"
#include "report/compare.hpp"
#include "report/report_json.hpp"
#include "report/report_markdown.hpp"
#include "report/robustness_report.hpp"

namespace bipedmc {
namespace {

/// 20 active coordinates: one sweep of the compass search costs 40 simulations, so a budget
/// of 80 is two sweeps.
std::string searched_text() {
  std::string t = with_key(paper_text(), "integrator", "abs_tol", "1e-8");
  t = with_key(t, "integrator", "rel_tol", "1e-8");
  t = with_key(t, "campaign", "worst_case_starts", "1");
  return with_key(t, "campaign", "worst_case_evaluations", "80");
}

std::string report_text(const std::string& file, const ReportOptions& options = {}) {
  return report_json(analyze(load_campaign(file), options)).dump(2) + "\n";
}

class ReportTest : public CampaignTest {
protected:
  /// `campaign` of the searched study, 16 samples, with `extra` flags.
  std::string campaign(const std::string& name, const Args& extra) {
    const std::string out = path(name + ".h5");
    Args args{"campaign", study_file("searched", searched_text()), "--samples", "16", "--quiet", "--out",
              out};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 0) << o.all();
    return out;
  }
};

TEST_F(ReportTest, TheStoredSearchIsThreadIndependentAndReportedAsIfRunNow) {
  const std::string two = campaign("two", {"--threads", "2"});
  const std::string one = campaign("one", {"--threads", "1"});
  expect_same_campaign(two, one); // /worst_case included

  CampaignData d = load_campaign(two);
  ASSERT_TRUE(d.worst_case.has_value()) << "the campaign stored no search";
  const WorstCaseSearch& stored = *d.worst_case;
  const std::vector<SearchObjectiveInfo> objectives = search_objectives(d.study);
  ASSERT_EQ(stored.objectives.size(), objectives.size());
  ASSERT_EQ(stored.objectives.size(), 5u);
  EXPECT_EQ(stored.starts, 1);
  EXPECT_EQ(stored.budget, 80);
  EXPECT_EQ(stored.method, "nlopt DIRECT-L + BOBYQA from the worst start, BOBYQA from the others");
  ASSERT_EQ(stored.corners.size(), 16u);
  for (size_t k = 0; k < stored.objectives.size(); ++k) {
    const WorstCaseObjective& o = stored.objectives[k];
    SCOPED_TRACE(o.name);
    EXPECT_EQ(o.name, objectives[k].name);
    ASSERT_EQ(o.runs.size(), 1u);
    const WorstCaseRun& r = o.runs[0];
    EXPECT_GT(r.evaluations, 0);
    EXPECT_LE(r.evaluations, 80);
    EXPECT_GE(r.best_value, r.start_value);
    // The corners are part of the worst case; the stored maxima are those of the points.
    ASSERT_GE(o.corner_best, 0);
    EXPECT_EQ(o.corner_max, objectives[k].f(stored.corners[static_cast<size_t>(o.corner_best)].metrics));
    EXPECT_EQ(o.searched_max, std::max({o.sampled_max, o.corner_max, r.best_value}));
    // The stored objective is the stored metrics' objective.
    EXPECT_EQ(objectives[k].f(r.best_metrics), r.best_value);
    EXPECT_EQ(r.best_metrics.at(kWallTime), 0.0);
  }
  EXPECT_GT(stored.objectives[0].searched_max, stored.objectives[0].sampled_max)
      << "the search found nothing beyond the samples: nothing was tested";

  // The report of the stored search is the report of the search run now, byte for byte.
  const std::string from_file = report_text(two);
  d.worst_case = search_worst_cases(d, 1);
  const std::string run_now = report_json(analyze(d, {})).dump(2) + "\n";
  EXPECT_EQ(from_file, run_now);
  const nlohmann::json j = nlohmann::json::parse(from_file);
  ASSERT_TRUE(j.contains("worst_case_search"));
  EXPECT_EQ(j["worst_case_search"]["tracking_ratio"]["runs"][0]["evaluations"],
            stored.objectives[0].runs[0].evaluations);
  EXPECT_EQ(j["worst_case_corners"].size(), 16u);

  // The header: the box and gains of the study, the boundary-layer bound 2 eps / (e Lambda)
  // they promise, every metric defined, the actuator of the peak torque named.
  const ControllerConfig& c = d.study.controller;
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_DOUBLE_EQ(j["study"]["boundary_layer_bound"][static_cast<size_t>(i)].get<double>(),
                     2.0 * c.epsilon[i] / (std::exp(1.0) * c.Lambda[i]));
  EXPECT_EQ(j["study"]["box"]["m"][2].get<double>(), d.study.uncertainty.bound.m[2]);
  EXPECT_EQ(j["study"]["gains"]["Lambda"][0].get<double>(), c.Lambda[0]);
  const nlohmann::json& peak = j["metrics"]["peak_tau"];
  const long worst = peak["worst_sample"]["index"].get<long>();
  int argmax = 0;
  for (int a = 1; a < kNumActuators; ++a)
    if (d.at(kPeakTau, worst, a) > d.at(kPeakTau, worst, argmax)) argmax = a;
  EXPECT_EQ(peak["worst_column"], kActuatorNames[static_cast<size_t>(argmax)]);
  EXPECT_EQ(peak["worst"].get<double>(), d.at(kPeakTau, worst, argmax));
  EXPECT_FALSE(j["metrics"]["mu_required"]["definition"].get<std::string>().empty());
  const std::string md = report_markdown(analyze(d, {}));
  const size_t verdict = md.find("No verdict"), tested = md.find("## What was tested"),
               outcomes = md.find("## Outcomes"), metrics = md.find("## Headline metrics");
  EXPECT_LT(verdict, tested) << md;
  EXPECT_LT(tested, outcomes) << md;
  EXPECT_LT(outcomes, metrics) << md;
  EXPECT_NE(md.find("| max_abs_e_y_h | µm | "), std::string::npos) << md;
  EXPECT_NE(md.find("| max_abs_e_theta_3 | mrad | "), std::string::npos) << md;
  EXPECT_NE(md.find("| min_normal_force | N | "), std::string::npos) << md;
  EXPECT_NE(md.find("sample | median [CI] | q10 [CI] | q1 [CI] |"), std::string::npos) << md;
  EXPECT_NE(md.find(" (" + std::string(kActuatorNames[static_cast<size_t>(argmax)]) + ") | "),
            std::string::npos)
      << md;
  for (const Headline& h : kHeadlines) {
    std::string cell; // the definition as a Markdown cell: '|' escaped
    for (const char ch : std::string(h.definition))
      cell += ch == '|' ? std::string("\\|") : std::string(1, ch);
    EXPECT_NE(md.find("| " + std::string(h.name) + " | " + cell + " |"), std::string::npos) << h.name;
  }

  // The command writes the same and reads only (no simulation: well under a second here).
  const auto start = std::chrono::steady_clock::now();
  const Outcome r = run({"report", two, "--threads", "1"});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.all();
  EXPECT_EQ(slurp(path("two.report.json")), from_file);
  EXPECT_EQ(slurp(path("two.report.md")), report_markdown(analyze(load_campaign(two), {})));
  EXPECT_NE(r.out.find("## Worst-case search\n\n| objective"), std::string::npos) << r.all();
  EXPECT_LT(seconds, 5.0) << "report took " << seconds << " s: does it simulate?";

  // --no-search leaves the stored search out, as the report without a search always was.
  const Outcome n = run({"report", two, "--no-search"});
  ASSERT_EQ(n.exit_code, 0) << n.all();
  EXPECT_EQ(n.out.find("Worst-case search"), std::string::npos) << n.all();
  EXPECT_FALSE(nlohmann::json::parse(slurp(path("two.report.json"))).contains("worst_case_search"));
}

TEST_F(ReportTest, AFileWithoutSearchIsReportedAsSuchUntilSearchOrResumeAddsIt) {
  const std::string with = campaign("with", {"--threads", "2"});
  const std::string without = campaign("without", {"--threads", "2", "--no-search"});
  EXPECT_FALSE(load_campaign(without).worst_case.has_value());
  const Outcome r = run({"report", without});
  ASSERT_EQ(r.exit_code, 0) << r.all();
  EXPECT_NE(r.out.find("Not in the campaign file"), std::string::npos) << r.all();
  EXPECT_NE(r.out.find("`bipedmc search " + without + "`"), std::string::npos) << r.all();
  EXPECT_FALSE(nlohmann::json::parse(slurp(path("without.report.json"))).contains("worst_case_search"));
  // Everything else is the report of the file with the search, without it.
  {
    ReportOptions no_search;
    no_search.search = false;
    nlohmann::ordered_json a = report_json(analyze(load_campaign(with), no_search)),
                           b = report_json(analyze(load_campaign(without), {}));
    a.erase("file"), b.erase("file");
    EXPECT_EQ(a.dump(), b.dump());
  }

  // A resume of the complete file runs the missing phase: the file of the run with the search.
  const std::string resumed = path("resumed.h5");
  fs::copy_file(without, resumed);
  const Outcome o = run({"campaign", study_file("searched", searched_text()), "--samples", "16", "--quiet",
                         "--threads", "1", "--resume", "--out", resumed});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.out.find("16 of 16 done (0 computed"), std::string::npos) << o.all();
  EXPECT_NE(o.out.find("worst case      tracking_ratio"), std::string::npos) << o.all();
  expect_same_campaign(with, resumed);
  EXPECT_TRUE(test::temporaries_beside(resumed).empty());

  // `bipedmc search` adds it too, and running it again replaces it by the same.
  for (int k = 0; k < 2; ++k) {
    const Outcome s = run({"search", without, "--threads", "2"});
    ASSERT_EQ(s.exit_code, 0) << s.all();
    expect_same_campaign(with, without);
  }
  const auto drop_file = [](std::string text) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
    j.erase("file");
    return j.dump();
  };
  EXPECT_EQ(drop_file(report_text(with)), drop_file(report_text(without)));
}

TEST_F(ReportTest, MergedShardsGetTheSearchOfTheWholeCampaign) {
  const std::string whole = campaign("whole", {"--threads", "2"});
  const std::string s0 = campaign("s0", {"--threads", "1", "--shard", "0/2"});
  const std::string s1 = campaign("s1", {"--threads", "1", "--shard", "1/2"});
  EXPECT_FALSE(load_campaign(s0).worst_case.has_value());
  const std::string merged = path("merged.h5");
  const Outcome m = run({"merge", merged, s0, s1, "--threads", "1"});
  ASSERT_EQ(m.exit_code, 0) << m.all();
  EXPECT_NE(m.out.find("worst case      tracking_ratio"), std::string::npos) << m.all();
  expect_same_campaign(whole, merged);
  const std::string bare = path("bare.h5");
  ASSERT_EQ(run({"merge", bare, s0, s1, "--no-search"}).exit_code, 0);
  EXPECT_FALSE(load_campaign(bare).worst_case.has_value());
}

TEST_F(ReportTest, KilledDuringTheSearchPhaseTheFileIsWholeAndResumeCompletesIt) {
  // The samples take ~0.3 s on one thread, the search 160 simulations (~2 s): most kills land
  // in the search.  Wherever they land, the file is a readable campaign with no or the whole
  // search, and a resume gives the uninterrupted file.
  const std::string ref = campaign("ref", {"--threads", "2"});
  const std::string study = study_file("searched", searched_text());
  std::mt19937 gen(10u);
  std::uniform_real_distribution<double> delay_s(0.4, 2.5);
  int during_search = 0;
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double delay = delay_s(gen);
    SCOPED_TRACE("SIGKILL after " + std::to_string(delay) + " s");
    const std::string out = path("killed" + std::to_string(iteration) + ".h5");
    const Args args{"campaign", study, "--samples", "16", "--quiet", "--threads", "1", "--out", out};
    const Child c = start(args);
    ASSERT_GT(c.pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(c.pid, SIGKILL);
    const Outcome k = finish(c);
    if (!fs::exists(out)) continue; // killed before the file was made
    bool searched = false, complete = false;
    ASSERT_NO_THROW({
      const CampaignData d = load_campaign(out);
      searched = d.worst_case.has_value();
      complete = d.counts.done == d.n;
    }) << "the killed run left an unreadable file";
    if (searched) {
      expect_same_campaign(ref, out); // a stored search is the whole search
    }
    during_search += complete && !searched;
    Args resume = args;
    resume.push_back("--resume");
    const Outcome r = run(resume);
    ASSERT_EQ(r.exit_code, 0) << r.all();
    expect_same_campaign(ref, out);
    RecordProperty(
        "killed_" + std::to_string(iteration),
        std::string(k.term_signal == SIGKILL ? "killed" : "finished") +
            (complete ? (searched ? ", searched" : ", samples done, no search") : ", samples pending"));
  }
  RecordProperty("kills_during_search", during_search);
}

TEST_F(ReportTest, SigtermDuringTheSearchStoresNothingAndResumeCompletesIt) {
  const std::string ref = campaign("ref", {"--threads", "2"});
  const std::string study = study_file("searched", searched_text());
  const std::string out = path("stopped.h5");
  const Args args{"campaign", study, "--samples", "16", "--quiet", "--threads", "1", "--out", out};
  const Child c = start(args);
  ASSERT_GT(c.pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1200)); // samples ~0.3 s, search ~2 s
  ::kill(c.pid, SIGTERM);
  const Outcome o = finish(c);
  EXPECT_EQ(o.term_signal, 0) << "the signal must be handled\n" << o.all();
  const bool in_search = o.err.find("during the worst-case search") != std::string::npos;
  if (in_search) {
    EXPECT_EQ(o.exit_code, 128 + SIGTERM) << o.all();
    EXPECT_NE(o.err.find("nothing of it was stored"), std::string::npos) << o.all();
    const CampaignData d = load_campaign(out);
    EXPECT_EQ(d.counts.done, d.n);
    EXPECT_FALSE(d.worst_case.has_value());
    EXPECT_TRUE(test::temporaries_beside(out).empty());
  }
  RecordProperty("stopped_in_search", in_search ? "yes" : "no");
  Args resume = args;
  resume.push_back("--resume");
  const Outcome r = run(resume);
  ASSERT_EQ(r.exit_code, 0) << r.all();
  expect_same_campaign(ref, out);
}

TEST_F(ReportTest, SearchRefusesAnIncompleteFileAndLeavesItUntouched) {
  const std::string shard = campaign("shard", {"--threads", "2", "--shard", "0/2"});
  EXPECT_FALSE(load_campaign(shard).worst_case.has_value()) << "a shard is not complete: no search";
  const std::string bytes = slurp(shard);
  const Outcome s = run({"search", shard});
  EXPECT_EQ(s.exit_code, 2) << s.all();
  EXPECT_NE(s.err.find("8 pending samples"), std::string::npos) << s.all();
  EXPECT_TRUE(slurp(shard) == bytes) << "the shard file was modified";
  const Outcome r = run({"report", shard});
  EXPECT_EQ(r.exit_code, 1) << r.all(); // not every sample done, as before
  EXPECT_NE(r.out.find("Not in the campaign file"), std::string::npos) << r.all();
  EXPECT_EQ(run({"search", path("missing.h5")}).exit_code, 2);
}

TEST_F(ReportTest, TheLoaderGivesReportAndCompareOneView) {
  const std::string a = campaign("a", {"--threads", "2", "--no-search"});
  const CampaignData d = load_campaign(a);
  EXPECT_EQ(d.n, 16);
  EXPECT_EQ(d.counts.done, 16);
  EXPECT_EQ(static_cast<long>(d.ok_rows.size()), d.counts.ok());
  EXPECT_EQ(static_cast<long>(d.failed_rows.size()), d.counts.closed_loop_failures());
  EXPECT_TRUE(d.current_layout());
  // mu_limit has one source, the stored study; the file's /campaign attribute agrees with it.
  EXPECT_EQ(d.mu_limit(), d.study.campaign.mu_limit);
  EXPECT_EQ(H5File::open(a).root().open_group("campaign").read_double_attribute("mu_limit"), d.mu_limit());
  const RobustnessReport r = analyze(d, {});
  EXPECT_EQ(r.mu_limit, d.mu_limit());
  EXPECT_EQ(r.done, d.counts.done);
  EXPECT_EQ(r.search_section, SearchSection::kNotStored);
  const nlohmann::ordered_json c = compare_campaigns(a, a, {});
  EXPECT_EQ(c["rates"]["mu_exceedance_rate"]["mu_limit"], d.mu_limit());
  EXPECT_EQ(c["baseline"]["done"], d.counts.done);
  EXPECT_EQ(c["baseline"]["complete_trajectories"], d.ok_rows.size());
  EXPECT_EQ(c["rates"]["failure_rate"]["baseline"]["k"], r.failure_rate.k);
  EXPECT_EQ(c["rates"]["mu_exceedance_rate"]["baseline"]["k"], r.mu_exceedance_rate.k);
  EXPECT_EQ(c["verdict"], "same");
  // Another mu_limit in the study text is refused by compare, with both values.
  const std::string b = path("b.h5");
  const Outcome o =
      run({"campaign", study_file("searched_mu", with_key(searched_text(), "campaign", "mu_limit", "0.5")),
           "--samples", "16", "--quiet", "--no-search", "--out", b});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  EXPECT_THROW(
      {
        try {
          compare_campaigns(a, b, {});
        } catch (const CampaignMismatch& e) {
          EXPECT_NE(std::string(e.what()).find("mu_limit differs (0.400000 in"), std::string::npos)
              << e.what();
          throw;
        }
      },
      CampaignMismatch);
}

} // namespace
} // namespace bipedmc
