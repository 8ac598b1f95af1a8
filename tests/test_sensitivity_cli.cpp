// `bipedmc sensitivity` end to end on a tiny Saltelli design of studies/paper.toml (N = 8,
// R = 2 Morris trajectories, tolerances 1e-6: 8 * 22 + 2 * 21 = 218 simulations): the file and
// report are written, the cost is N (d + 2) with d = 20, the indices and every value are bit
// for bit the same on 1 and 2 threads, an existing output is refused without --force; and
// `bipedmc rare` (subset simulation, N = 20 per level) gives the same estimate on 1 and 2
// threads with the stated cost.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop
#include "report/headline.hpp"

namespace bipedmc {
namespace {

std::string tiny_text() {
  return with_key(with_key(paper_text(), "integrator", "abs_tol", "1e-6"), "integrator", "rel_tol", "1e-6");
}

class SensitivityCli : public CampaignTest {};

TEST_F(SensitivityCli, WritesTheIndicesIdenticallyOnAnyThreadCount) {
  const std::string study = study_file("sensitivity_tiny", tiny_text());
  const std::string one = path("one.h5"), two = path("two.h5");
  const Outcome a = run(
      {"sensitivity", study, "-n", "8", "--morris", "2", "--bootstrap", "50", "-j", "1", "-q", "--out", one});
  ASSERT_EQ(a.exit_code, 0) << a.all();
  EXPECT_NE(a.out.find("218 simulations"), std::string::npos) << a.out;
  const Outcome b = run(
      {"sensitivity", study, "-n", "8", "--morris", "2", "--bootstrap", "50", "-j", "2", "-q", "--out", two});
  ASSERT_EQ(b.exit_code, 0) << b.all();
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
  const std::string md = slurp(path("one.md"));
  EXPECT_NE(md.find("## max_abs_e_x_h [m]"), std::string::npos) << md;
  EXPECT_NE(md.find("N (d + 2) = 176 simulations"), std::string::npos) << md;
  EXPECT_NE(md.find("rank (PRCC)"), std::string::npos) << md;
  // Refused without --force, the file untouched.
  const Outcome again = run({"sensitivity", study, "-n", "8", "--morris", "0", "-q", "--out", one});
  EXPECT_EQ(again.exit_code, 2) << again.all();
  EXPECT_EQ(read_datasets(one).at("sobol/values").bytes, da.at("sobol/values").bytes);
}

TEST_F(SensitivityCli, RareEventEstimateIsTheSameOnAnyThreadCount) {
  const std::string study = study_file("rare_tiny", tiny_text());
  const std::string one = path("one.json"), two = path("two.json");
  // mu_required >= 0.27: about the 95 % quantile over the paper's box, two levels at p0 = 0.1.
  const Args args{"rare", study, "--metric", "mu_required", "--limit", "0.27", "-n", "20", "--p0", "0.1"};
  Args a1 = args, a2 = args;
  a1.insert(a1.end(), {"-j", "1", "--json", one});
  a2.insert(a2.end(), {"-j", "2", "--json", two});
  const Outcome o1 = run(a1), o2 = run(a2);
  ASSERT_EQ(o1.exit_code, 0) << o1.all();
  ASSERT_EQ(o2.exit_code, 0) << o2.all();
  const auto j1 = nlohmann::json::parse(slurp(one)), j2 = nlohmann::json::parse(slurp(two));
  EXPECT_EQ(j1["probability"], j2["probability"]);
  EXPECT_EQ(j1["cv"], j2["cv"]);
  EXPECT_EQ(j1["thresholds"], j2["thresholds"]);
  const long levels = j1["levels"].get<long>();
  EXPECT_EQ(j1["evaluations"].get<long>(), 20 + (levels - 1) * 18);
  EXPECT_GT(j1["probability"].get<double>(), 0.0);
  EXPECT_LT(j1["probability"].get<double>(), 0.5);
  EXPECT_EQ(run({"rare", study, "--metric", "mu", "--limit", "0.3"}).exit_code, 2);
}

} // namespace
} // namespace bipedmc
