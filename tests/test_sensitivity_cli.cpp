// `bipedmc sensitivity` end to end on a tiny Saltelli design of studies/paper.toml (N = 8,
// R = 2 Morris trajectories, tolerances 1e-6: 8 * 22 + 2 * 21 = 218 simulations): the file and
// report are written, the cost is N (d + 2) with d = 20, the indices and every value are bit
// for bit the same on 1 and 2 threads, an existing output is refused without --force.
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

} // namespace
} // namespace bipedmc
