// The sensitivity and rare-event pipelines (src/app/sensitivity_analysis.hpp, rare_event.hpp)
// in process, on a tiny Saltelli design of studies/paper.toml (N = 8, R = 2 Morris
// trajectories, tolerances 1e-6: 8 * 22 + 2 * 21 = 218 simulations): the file and report are
// written, the cost is N (d + 2) with d = 20, the indices and every value are bit for bit the
// same on 1 and 2 threads, an existing output is refused without overwrite and left untouched;
// subset simulation (N = 20 per level) gives the same estimate on 1 and 2 threads with the stated
// cost.  One run of each command checks that the CLI is the same call.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop
#include "app/rare_event.hpp"
#include "app/sensitivity_analysis.hpp"
#include "base/errors.hpp"
#include "io/study_file.hpp"
#include "report/headline.hpp"

namespace bipedmc {
namespace {

std::string tiny_text() {
  return with_key(with_key(paper_text(), "integrator", "abs_tol", "1e-6"), "integrator", "rel_tol", "1e-6");
}

class SensitivityPipeline : public CampaignTest {};

SensitivityOptions tiny_options(int threads) {
  SensitivityOptions o;
  o.samples = 8;
  o.morris = 2;
  o.bootstrap = 50;
  o.threads = threads;
  o.progress = false;
  return o;
}

TEST_F(SensitivityPipeline, WritesTheIndicesIdenticallyOnAnyThreadCount) {
  const std::string study_path = study_file("sensitivity_tiny", tiny_text());
  const StudyConfig study = load_study(study_path);
  const std::string one = path("one.h5"), two = path("two.h5");
  const SensitivityAnalysis a = sensitivity_analysis(study, tiny_options(1));
  const SensitivityAnalysis b = sensitivity_analysis(study, tiny_options(2));
  EXPECT_EQ(a.simulations(), 218);
  EXPECT_EQ(a.d(), 20);
  write_sensitivity(one, a, false);
  write_sensitivity(two, b, false);
  const auto da = read_datasets(one), db = read_datasets(two);
  ASSERT_EQ(da.size(), db.size());
  EXPECT_TRUE(da.count("sobol/values") && da.count("max_abs_e_x_h/total") && da.count("morris/values"));
  for (const auto& [name, d] : da) {
    ASSERT_TRUE(db.count(name)) << name;
    EXPECT_EQ(d.dims, db.at(name).dims) << name;
    EXPECT_EQ(d.bytes, db.at(name).bytes) << name << " differs between 1 and 2 threads";
  }
  EXPECT_EQ(da.at("sobol/values").dims[0], 8u * 22u);
  EXPECT_EQ(da.at("sobol/values").dims[1], static_cast<hsize_t>(kNumHeadlines));
  EXPECT_EQ(da.at("max_abs_e_x_h/total").dims[0], 20u);
  const std::string md = sensitivity_markdown(a);
  EXPECT_NE(md.find("## max_abs_e_x_h [m]"), std::string::npos) << md;
  EXPECT_NE(md.find("N (d + 2) = 176 simulations"), std::string::npos) << md;
  EXPECT_NE(md.find("rank (PRCC)"), std::string::npos) << md;
  // Refused without overwrite, the file untouched, no temporary left.
  EXPECT_THROW(write_sensitivity(one, b, false), OutputExists);
  EXPECT_EQ(read_datasets(one).at("sobol/values").bytes, da.at("sobol/values").bytes);
  // The command line is the same call: its file equals the pipeline's, bit for bit; and it
  // refuses an existing output without --force (exit 2).
  const std::string cli = path("cli.h5");
  const Outcome o = run({"sensitivity", study_path, "-n", "8", "--morris", "2", "--bootstrap", "50", "-j",
                         "2", "-q", "--out", cli});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.out.find("218 simulations"), std::string::npos) << o.out;
  for (const auto& [name, d] : read_datasets(cli))
    EXPECT_EQ(d.bytes, da.at(name).bytes) << name;
  EXPECT_EQ(run({"sensitivity", study_path, "-n", "8", "--morris", "0", "-q", "--out", cli}).exit_code, 2);
  for (const auto& entry : fs::directory_iterator(fs::path(one).parent_path()))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos)
        << "temporary file left: " << entry.path();
}

RareEventOptions rare_options(int threads) {
  RareEventOptions o;
  // mu_required >= 0.27: about the 95 % quantile over the paper's box, two levels at p0 = 0.1.
  o.metric = "mu_required";
  o.limit = 0.27;
  o.subset.n = 20;
  o.subset.p0 = 0.1;
  o.threads = threads;
  o.progress = false;
  return o;
}

TEST_F(SensitivityPipeline, RareEventEstimateIsTheSameOnAnyThreadCount) {
  const std::string study_path = study_file("rare_tiny", tiny_text());
  const StudyConfig study = load_study(study_path);
  const RareEvent r1 = rare_event(study, rare_options(1)), r2 = rare_event(study, rare_options(2));
  EXPECT_EQ(r1.result.probability, r2.result.probability);
  EXPECT_EQ(r1.result.cv, r2.result.cv);
  EXPECT_EQ(r1.result.thresholds, r2.result.thresholds);
  const long levels = r1.result.levels;
  EXPECT_EQ(r1.result.evaluations, 20 + (levels - 1) * 18);
  EXPECT_GT(r1.result.probability, 0.0);
  EXPECT_LT(r1.result.probability, 0.5);
  RareEventOptions bad = rare_options(1);
  bad.metric = "mu";
  EXPECT_THROW(rare_event(study, bad), UsageError);
  // The command line: the same estimate in its JSON; an unknown metric is exit 2.
  const std::string json = path("rare.json");
  const Outcome o = run({"rare", study_path, "--metric", "mu_required", "--limit", "0.27", "-n", "20", "--p0",
                         "0.1", "-j", "2", "--json", json});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  const auto j = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(j["probability"].get<double>(), r1.result.probability);
  EXPECT_EQ(j["thresholds"].get<std::vector<double>>(), r1.result.thresholds);
  EXPECT_EQ(run({"rare", study_path, "--metric", "mu", "--limit", "0.3"}).exit_code, 2);
}

} // namespace
} // namespace bipedmc
