// The bipedmc executable end to end: exit statuses, messages, and what it leaves on disk.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_test_util.hpp"
#include "io/hdf5_file.hpp"

namespace fs = std::filesystem;

namespace {

using bipedmc::test::CliRun;
using bipedmc::test::run;

class CliTest : public bipedmc::test::TempDirTest {
protected:
  CliTest() : TempDirTest("bipedmc_cli") {}
  static std::string study(const std::string& name) {
    return std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml";
  }
};

TEST_F(CliTest, SimulateWritesTheFileAndSucceeds) {
  const std::string out = (dir_ / "nominal.h5").string();
  const CliRun r = run("simulate " + study("nominal") + " --out " + out);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("status          ok"), std::string::npos) << r.output;
  bipedmc::H5File f = bipedmc::H5File::open(out, bipedmc::H5File::Access::kReadOnly);
  EXPECT_EQ(f.root().open_dataset("trajectory/tau").shape()[1], 6u);
}

TEST_F(CliTest, CampaignSaysWhenSamplesLeftTheBoundaryLayerAndOnlyThen) {
  // The sampled-data loop (1 kHz) leaves |s_i| <= epsilon_i between control instants before it
  // loses contact (exit 1, its samples recorded; the line counts the rows up to the failure), the
  // continuous-time paper loop does not: the campaign's diagnostic line for the first only.
  const std::string sampled = (dir_ / "sampled.h5").string(), ideal = (dir_ / "ideal.h5").string();
  const CliRun a =
      run("campaign " + study("paper_1khz") + " --samples 8 --no-search --quiet --out " + sampled);
  EXPECT_EQ(a.status, 1) << a.output;
  EXPECT_NE(a.output.find("boundary layer  2 of 8 samples left"), std::string::npos) << a.output;
  EXPECT_NE(a.output.find("2 of them before they slipped or lost contact"), std::string::npos) << a.output;
  const CliRun b = run("campaign " + study("paper") + " --samples 8 --no-search --quiet --out " + ideal);
  EXPECT_EQ(b.status, 0) << b.output;
  EXPECT_EQ(b.output.find("boundary layer"), std::string::npos) << b.output;
}

TEST_F(CliTest, AStudyThatSetsNothingSaysSoAndRunsTheDefaults) {
  // Empty, a UTF-8 byte-order mark alone, comments alone: one line, then the defaults run.
  for (const char* text : {"", "\xef\xbb\xbf", "# nothing here\n[controller]\n"}) {
    const std::string path = write("nothing.toml", text);
    const CliRun r = run("simulate " + path + " --out " + (dir_ / "nothing.h5").string());
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("bipedmc: note: " + path + " sets no setting: every section runs its defaults"),
              std::string::npos)
        << r.output;
  }
  const CliRun r = run("simulate " + study("nominal") + " --out " + (dir_ / "nominal.h5").string());
  EXPECT_EQ(r.output.find("sets no setting"), std::string::npos) << r.output;
}

struct BadStudy {
  const char* name;
  const char* text;
  const char* key;
};

class CliBadStudy : public CliTest, public ::testing::WithParamInterface<BadStudy> {};

TEST_P(CliBadStudy, ExitsTwoNamesKeyAndFileAndTouchesNoOutput) {
  const std::string path = write("bad.toml", GetParam().text);
  const std::string out = (dir_ / "out.h5").string();
  const std::string existing = (dir_ / "existing.h5").string();
  std::ofstream(existing) << "precious";
  for (const std::string& target : {out, existing}) {
    const CliRun r = run("simulate " + path + " --out " + target);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(GetParam().key), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
  std::ifstream in(existing);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "precious");
}

INSTANTIATE_TEST_SUITE_P(
    Studies, CliBadStudy,
    ::testing::Values(BadStudy{"unknown_key", "[controller]\nLamda = 3\n", "controller.Lamda"},
                      BadStudy{"wrong_type", "[controller]\nLambda = \"fast\"\n", "controller.Lambda"},
                      BadStudy{"negative_mass", "[robot]\nm = [2.23, 5.28, -14.79, 5.28, 2.23]\n", "robot.m"},
                      BadStudy{"error_out_of_range", "[perturbation]\nm = 1.0\n", "perturbation.m"},
                      BadStudy{"lambda_not_positive", "[controller]\nLambda = 0\n", "controller.Lambda"},
                      BadStudy{"syntax", "[controller\nLambda = 3\n", "invalid TOML"}),
    [](const ::testing::TestParamInfo<BadStudy>& info) { return std::string(info.param.name); });

TEST_F(CliTest, MissingStudyFileExitsTwo) {
  const CliRun r = run("simulate " + (dir_ / "nope.toml").string() + " --out " + (dir_ / "o.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("nope.toml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.h5"));
}

TEST_F(CliTest, BadFlagsExitTwo) {
  EXPECT_EQ(run("simulate").status, 2);
  EXPECT_EQ(run("simulate " + study("nominal") + " --no-such-flag").status, 2);
  EXPECT_EQ(run("no-such-command").status, 2);
  EXPECT_EQ(run("--help").status, 0);
}

TEST_F(CliTest, InfeasibleSlidingConditionIsRefusedWithReason) {
  // sigma = 0 makes nu = 1 / k_min > 1: (21) has no alpha, the design refuses.
  const std::string path = write("infeasible.toml", "[controller]\nsigma = 0\nalpha_from_epsilon = true\n");
  const CliRun r = run("simulate " + path + " --out " + (dir_ / "o.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("nu"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.h5"));
}

} // namespace
