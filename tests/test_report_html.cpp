// The HTML report (report/report_html.hpp, `bipedmc report FILE --html`): one file that names
// nothing outside it, whose figures count the samples the analysis counts and whose every point
// links to the command that replays it.  tests/html_report_test.sh loads it in a real browser.
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"

#include "app/html_report.hpp"
#include "campaign/campaign_data.hpp"
#include "report/compare.hpp"
#include "report/report_html.hpp"
#include "report/robustness_report.hpp"

namespace bipedmc {
namespace {

/// studies/paper_margin.toml (requirements with a yield target: a verdict) with a short search.
std::string margin_text() {
  std::string t = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper_margin.toml");
  t = with_key(t, "campaign", "worst_case_starts", "1");
  return with_key(t, "campaign", "worst_case_evaluations", "30");
}

size_t occurrences(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size()))
    ++n;
  return n;
}

class ReportHtml : public CampaignTest {
protected:
  std::string campaign() {
    const std::string out = path("c.h5");
    const Outcome o = run(
        {"campaign", study_file("margin_html", margin_text()), "--samples", "40", "--quiet", "--out", out});
    EXPECT_LE(o.exit_code, 4) << o.all();
    EXPECT_NE(o.exit_code, 2) << o.all();
    return out;
  }
};

TEST(HtmlEscape, EscapesTheFiveCharacters) {
  EXPECT_EQ(html_escape("<a href=\"x\">&'b"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;b");
  EXPECT_EQ(html_escape("plain µm"), "plain µm");
}

TEST_F(ReportHtml, OneFileWhoseFiguresCountTheAnalysisSamplesAndWhosePointsReplay) {
  const std::string file = campaign();
  const CampaignData d = load_campaign(file);
  const RobustnessReport r = analyze(d, {});
  std::string warning;
  const std::string html = html_report(r, d, file, &warning);
  EXPECT_EQ(warning, "");
  // Nothing to fetch.
  for (const char* outside : {"http://", "https://", "<script", "<img", "<link", "<iframe", "src="})
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
  // The verdict banner is the analysis' verdict.
  ASSERT_TRUE(r.requirements.has_target);
  EXPECT_NE(html.find(std::string("class=\"verdict ") + to_string(r.requirements.verdict.verdict) +
                      "\"><b>Verdict: " + to_string(r.requirements.verdict.verdict)),
            std::string::npos);
  // One histogram per headline metric, over the samples the analysis counts as ok with a value.
  for (const HeadlineSummary& m : r.metrics) {
    if (m.n == 0) continue;
    SCOPED_TRACE(m.headline->name);
    EXPECT_EQ(occurrences(html, std::string("<title>") + m.headline->name + ": histogram of " +
                                    std::to_string(m.n - m.censored) + " samples that ended ok</title>"),
              1u);
    // Its worst sample is a link to the row of the command that replays it.
    EXPECT_NE(html.find("bipedmc simulate --from " + file + " --sample " +
                        std::to_string(m.worst_sample.index) + "</code>"),
              std::string::npos);
  }
  // Every stored worst point has its replay command.
  ASSERT_TRUE(d.worst_case.has_value());
  for (const WorstCaseObjective& o : d.worst_case->objectives)
    EXPECT_NE(html.find("bipedmc simulate --from " + file + " --worst " + o.name + "</code>"),
              std::string::npos)
        << o.name;
  // Every link has its row, every row is linked.
  const size_t rows = occurrences(html, "<tr id=\"p");
  EXPECT_GT(rows, 0u);
  for (size_t k = 1; k <= rows; ++k) {
    EXPECT_EQ(occurrences(html, "<tr id=\"p" + std::to_string(k) + "\">"), 1u) << k;
    EXPECT_GT(occurrences(html, "href=\"#p" + std::to_string(k) + "\""), 0u) << k;
  }
  EXPECT_EQ(occurrences(html, "<tr id=\"p" + std::to_string(rows + 1) + "\">"), 0u);
  // The trajectories of the sample worst_sample_to_replay chooses: the worst of the most headlines.
  std::string why;
  const long worst = worst_sample_to_replay(r, why);
  ASSERT_GE(worst, 0);
  int of = 0, most = 0;
  std::map<long, int> count;
  for (const HeadlineSummary& m : r.metrics)
    if (m.n > 0 && m.headline->compared) most = std::max(most, ++count[m.worst_sample.index]);
  of = count[worst];
  EXPECT_EQ(of, most);
  EXPECT_EQ(why, "the worst sample of " + std::to_string(most) + " of the compared headline metrics");
  EXPECT_EQ(occurrences(html, "<svg class=\"figure\" data-metric=\"e_"), 3u);
  EXPECT_NE(html.find("id=\"trajectories\""), std::string::npos);
}

TEST_F(ReportHtml, ComparePageHasTheVerdictTheTablesAndAShiftFigurePerMetric) {
  const std::string file = campaign();
  const nlohmann::ordered_json c = compare_campaigns(file, file, {});
  ASSERT_EQ(c["verdict"], "same"); // a campaign against itself: paired, every difference 0
  const std::string html = compare_html(c);
  for (const char* outside : {"http://", "https://", "<script", "<img", "<link", "src="})
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
  EXPECT_NE(html.find("<div id=\"verdict\" class=\"verdict none\"><b>Verdict: same</b>"), std::string::npos);
  size_t figures = 0;
  for (const auto& [name, m] : c["metrics"].items()) {
    if (!m.contains("quantile_shifts")) continue;
    ++figures;
    EXPECT_NE(html.find("<svg class=\"figure\" data-metric=\"" + name + "\""), std::string::npos) << name;
    EXPECT_NE(html.find("<td>" + name + " ["), std::string::npos) << name; // its row of the table
  }
  EXPECT_GT(figures, 0u);
  EXPECT_EQ(occurrences(html, "<svg class=\"figure\""), figures);
  // The command writes the same page.
  const std::string out = path("cmp.html");
  const Outcome o = run({"compare", file, file, "--html", out});
  EXPECT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.out.find("wrote " + out), std::string::npos) << o.out;
}

TEST_F(ReportHtml, TheCommandWritesItBesideTheFileOrWhereAsked) {
  const std::string file = campaign();
  const Outcome beside = run({"report", file, "--html"});
  EXPECT_LE(beside.exit_code, 4) << beside.all();
  const std::string page = path("c.report.html");
  EXPECT_TRUE(fs::exists(page)) << beside.all();
  EXPECT_NE(beside.out.find("and " + page), std::string::npos) << beside.out;
  const std::string elsewhere = path("sub_report.html");
  const Outcome asked = run({"report", file, "--html", elsewhere});
  EXPECT_LE(asked.exit_code, 4) << asked.all();
  // The same page, wherever it is written.
  EXPECT_EQ(slurp(elsewhere), slurp(page));
  // --margin: the margin result's section, its yield curves and tornado; a file that is not one is
  // refused with one line naming it (exit 2), and nothing is written.
  const std::string margin =
      (fs::path(BIPEDMC_SOURCE_DIR) / "results" / "margin_paper" / "paper_margin.json").string();
  const std::string with_margin = path("margin_report.html");
  const Outcome m = run({"report", file, "--html", with_margin, "--margin", margin});
  EXPECT_LE(m.exit_code, 4) << m.all();
  const std::string page_m = slurp(with_margin);
  for (const char* part :
       {"<table id=\"margins\">", "data-metric=\"yield_parameters\"", "data-metric=\"tornado\""})
    EXPECT_NE(page_m.find(part), std::string::npos) << part;
  const std::string refused = path("refused.html");
  const Outcome bad = run({"report", file, "--html", refused, "--margin", file});
  EXPECT_EQ(bad.exit_code, 2) << bad.all();
  EXPECT_NE(bad.err.find(file + ": not the JSON of bipedmc margin"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(fs::exists(refused));
  // No file is left behind in the directory but the reports.
  for (const auto& entry : fs::directory_iterator(path("")))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

} // namespace
} // namespace bipedmc
