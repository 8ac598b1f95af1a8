// Tests of the study-file reader (io/study_file.hpp).
#include "io/study_file.hpp"

#include "config/study_equality.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

namespace bipedmc {
namespace {

constexpr const char* kFile = "bad.toml";

StudyConfig parse(const std::string& text) {
  return parse_study(text, kFile);
}

/// The StudyError thrown by parsing `text` (fails the test when nothing is thrown).
StudyError parse_error(const std::string& text) {
  try {
    parse(text);
  } catch (const StudyError& e) {
    return e;
  }
  ADD_FAILURE() << "no StudyError for:\n" << text;
  return StudyError("", "", "");
}

void expect_vec_eq(const Eigen::VectorXd& actual, const Eigen::VectorXd& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (Eigen::Index i = 0; i < actual.size(); ++i)
    EXPECT_DOUBLE_EQ(actual[i], expected[i]) << "entry " << i;
}

Vec3 vec3(double a, double b, double c) {
  return Vec3(a, b, c);
}

Vec5 vec5(double a, double b, double c, double d, double e) {
  Vec5 v;
  v << a, b, c, d, e;
  return v;
}

/// Every setting of two configs (source_path and source_text are not settings), doubles
/// bitwise: the equality archive over the one description (config/study_equality.hpp).
void expect_config_eq(const StudyConfig& a, const StudyConfig& b) {
  for (const std::string& difference : setting_differences(a, b))
    ADD_FAILURE() << difference;
}

/// Writes `text` to a fresh file in the test's temporary directory and returns its path.
std::string write_temp_file(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::path(::testing::TempDir()) / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// --- Valid files -------------------------------------------------------------------------

TEST(StudyFile, OutputRowsUpToTheBoundAreAccepted) {
  // 0.1 s at 1e-7 s: 1 000 001 rows, one more than the default bound; at 1e-6 s 100 001 rows.
  EXPECT_EQ(parse_study("[integrator]\ndt_output = 1e-6\n", "rows.toml").integrator.max_output_rows, 1000000);
  EXPECT_EQ(output_row_count(0.1, parse_study("[integrator]\ndt_output = 1e-6\n", "rows.toml").integrator),
            100001.0);
  EXPECT_THROW(parse_study("[integrator]\ndt_output = 1e-7\n", "rows.toml"), StudyError);
  EXPECT_NO_THROW(parse_study("[integrator]\ndt_output = 1e-7\nmax_output_rows = 1000001\n", "rows.toml"));
}

TEST(StudyFile, EmptyFileGivesDefaults) {
  const StudyConfig cfg = parse("");
  const StudyConfig defaults; // default members (StudyConfig{} trips a GCC 12 false -Wmaybe-uninitialized)
  expect_config_eq(cfg, defaults);
  EXPECT_TRUE(cfg.source_path.empty());
  EXPECT_TRUE(cfg.source_text.empty());
}

TEST(StudyFile, UncertaintyAndCampaignDefaults) {
  const StudyConfig cfg = parse("");
  EXPECT_EQ(cfg.uncertainty.mode, UncertaintyMode::kModelError);
  EXPECT_EQ(cfg.uncertainty.side, BoundSide::kSymmetric);
  expect_vec_eq(cfg.uncertainty.bound.m, Vec5::Constant(0.4));
  expect_vec_eq(cfg.uncertainty.bound.I, Vec5::Constant(0.4));
  expect_vec_eq(cfg.uncertainty.bound.l, Vec5::Constant(0.1));
  expect_vec_eq(cfg.uncertainty.bound.d, Vec5::Constant(0.1));
  expect_vec_eq(cfg.uncertainty.p_error_bound, Vec3::Zero());
  expect_vec_eq(cfg.uncertainty.p_dot_error_bound, Vec3::Zero());
  EXPECT_EQ(cfg.campaign.samples, 1000);
  EXPECT_DOUBLE_EQ(cfg.campaign.target_epsilon, 0.0);
  EXPECT_DOUBLE_EQ(cfg.campaign.target_delta, 0.0);
  EXPECT_EQ(cfg.campaign.seed, 1u);
  EXPECT_EQ(cfg.campaign.design, SamplingDesign::kRandom);
  EXPECT_EQ(cfg.campaign.threads, 0);
  EXPECT_EQ(cfg.campaign.block, 128);
  EXPECT_DOUBLE_EQ(cfg.campaign.mu_limit, 0.4);
  EXPECT_EQ(cfg.campaign.worst_case_starts, 3);
  EXPECT_EQ(cfg.campaign.worst_case_evaluations, 200);
}

TEST(StudyFile, EmptySectionsAndCommentsGiveDefaults) {
  const std::string text = "# only comments\n[study]\n[robot]\n[perturbation]\n[controller]\n[reference]\n"
                           "x_h = {}\n[initial]\n[integrator]\n[uncertainty]\n[campaign]\n";
  const StudyConfig cfg = parse(text);
  const StudyConfig defaults; // default members (StudyConfig{} trips a GCC 12 false -Wmaybe-uninitialized)
  expect_config_eq(cfg, defaults);
  EXPECT_EQ(cfg.source_text, text);
}

const char* const kFullStudy = R"(
[study]
name = "full"
description = "every key"

[robot]
m = [1, 2, 3, 4, 5]
I = [0.1, 0.2, 0.3, 0.4, 0.5]
l = [0.3, 0.3, 0.5, 0.3, 0.3]
d = [0.1, 0.15, 0.2, 0.25, 0.3]
g = 9.8
L = 0.7

[perturbation]
mode = "plant_variation"
m = [0.1, 0.2, 0.3, 0.4, 0.5]
I = 0.4
l = 0.1
d = [0, 0.05, 0.1, 0.15, 0.2]
direction = { m = -1, I = 1, l = -1, d = 1 }

[controller]
Lambda = [10, 20, 30]
alpha = [100, 200, 300]
sigma = [1, 2, 3]
eta = [1, 2, 3, 4, 5]
epsilon = [0.01, 0.02, 0.03]
k_min = 1.5
switching = "sign"
alpha_from_epsilon = true
alpha_safety = 1.5
distribution = "friction_optimal"
min_load_share = 0.25

[reference]
duration = 0.2
x_h = { start = 0.1, end = 0.2, v_start = 0.3, v_end = 0.4, a_start = 0.5, a_end = 0.6 }
y_h = { start = 0.45, end = 0.46, v_start = 0.01, v_end = 0.02, a_start = 0.03, a_end = 0.04 }
theta_3 = { start = 0.05, end = -0.05, v_start = 0.1, v_end = -0.1, a_start = 1, a_end = -1 }

[initial]
p_error = [0.001, -0.002, 0.01]
p_dot_error = [0.1, 0.2, -0.3]

[integrator]
stepper = "rk4"
abs_tol = 1e-8
rel_tol = 1e-7
dt_output = 0.002
dt_fixed = 1e-6
max_steps = 12345

[uncertainty]
mode = "plant_variation"
side = "one_sided"
m = [0.4, 0.4, 0.2, 0.4, 0.4]
I = 0.3
l = 0
d = [0.05, 0.1, 0.15, 0.2, 0.25]
p_error = [0.001, 0.002, 0.01]
p_dot_error = [0.01, 0, 0.1]

[campaign]
samples = 500
target_epsilon = 0.01
target_delta = 0.001
seed = 42
design = "sobol"
threads = 4
block = 64
mu_limit = 0.6
worst_case_starts = 5
worst_case_evaluations = 0
)";

TEST(StudyFile, FullExampleReadsEveryKey) {
  StudyConfig expected;
  expected.name = "full";
  expected.description = "every key";
  expected.robot.m = vec5(1, 2, 3, 4, 5);
  expected.robot.I = vec5(0.1, 0.2, 0.3, 0.4, 0.5);
  expected.robot.l = vec5(0.3, 0.3, 0.5, 0.3, 0.3);
  expected.robot.d = vec5(0.1, 0.15, 0.2, 0.25, 0.3);
  expected.robot.g = 9.8;
  expected.robot.L = 0.7;
  expected.perturbation.mode = UncertaintyMode::kPlantVariation;
  expected.perturbation.errors.m = -vec5(0.1, 0.2, 0.3, 0.4, 0.5);
  expected.perturbation.errors.I = Vec5::Constant(0.4);
  expected.perturbation.errors.l = Vec5::Constant(-0.1);
  expected.perturbation.errors.d = vec5(0, 0.05, 0.1, 0.15, 0.2);
  expected.controller.Lambda = vec3(10, 20, 30);
  expected.controller.alpha = vec3(100, 200, 300);
  expected.controller.sigma = vec3(1, 2, 3);
  expected.controller.eta = vec5(1, 2, 3, 4, 5);
  expected.controller.epsilon = vec3(0.01, 0.02, 0.03);
  expected.controller.k_min = 1.5;
  expected.controller.switching = Switching::kSign;
  expected.controller.alpha_from_epsilon = true;
  expected.controller.alpha_safety = 1.5;
  expected.controller.distribution = TorqueDistribution::kFrictionOptimal;
  expected.controller.min_load_share = 0.25;
  expected.reference.duration = 0.2;
  expected.reference.x_h = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  expected.reference.y_h = {0.45, 0.46, 0.01, 0.02, 0.03, 0.04};
  expected.reference.theta_3 = {0.05, -0.05, 0.1, -0.1, 1, -1};
  expected.initial.p_error = vec3(0.001, -0.002, 0.01);
  expected.initial.p_dot_error = vec3(0.1, 0.2, -0.3);
  expected.integrator.stepper = "rk4";
  expected.integrator.abs_tol = 1e-8;
  expected.integrator.rel_tol = 1e-7;
  expected.integrator.dt_output = 0.002;
  expected.integrator.dt_fixed = 1e-6;
  expected.integrator.max_steps = 12345;
  expected.uncertainty.mode = UncertaintyMode::kPlantVariation;
  expected.uncertainty.side = BoundSide::kOneSided;
  expected.uncertainty.bound.m = vec5(0.4, 0.4, 0.2, 0.4, 0.4);
  expected.uncertainty.bound.I = Vec5::Constant(0.3);
  expected.uncertainty.bound.l = Vec5::Zero();
  expected.uncertainty.bound.d = vec5(0.05, 0.1, 0.15, 0.2, 0.25);
  expected.uncertainty.p_error_bound = vec3(0.001, 0.002, 0.01);
  expected.uncertainty.p_dot_error_bound = vec3(0.01, 0, 0.1);
  expected.campaign.samples = 500;
  expected.campaign.target_epsilon = 0.01;
  expected.campaign.target_delta = 0.001;
  expected.campaign.seed = 42;
  expected.campaign.design = SamplingDesign::kSobol;
  expected.campaign.threads = 4;
  expected.campaign.block = 64;
  expected.campaign.mu_limit = 0.6;
  expected.campaign.worst_case_starts = 5;
  expected.campaign.worst_case_evaluations = 0;

  const StudyConfig cfg = parse(kFullStudy);
  expect_config_eq(cfg, expected);
  EXPECT_EQ(cfg.source_text, kFullStudy);
}

TEST(StudyFile, ScalarsBroadcastToVectors) {
  const StudyConfig cfg =
      parse("[robot]\nm = 3\nI = 0.05\n[perturbation]\nm = 0.4\n"
            "[controller]\nLambda = 15\nalpha = 100.5\nsigma = 0\neta = 7\nepsilon = 0.02\n"
            "[initial]\np_error = 0.01\np_dot_error = -1\n");
  expect_vec_eq(cfg.robot.m, Vec5::Constant(3.0));
  expect_vec_eq(cfg.robot.I, Vec5::Constant(0.05));
  expect_vec_eq(cfg.perturbation.errors.m, Vec5::Constant(0.4));
  expect_vec_eq(cfg.controller.Lambda, Vec3::Constant(15.0));
  expect_vec_eq(cfg.controller.alpha, Vec3::Constant(100.5));
  expect_vec_eq(cfg.controller.sigma, Vec3::Zero());
  expect_vec_eq(cfg.controller.eta, Vec5::Constant(7.0));
  expect_vec_eq(cfg.controller.epsilon, Vec3::Constant(0.02));
  expect_vec_eq(cfg.initial.p_error, Vec3::Constant(0.01));
  expect_vec_eq(cfg.initial.p_dot_error, Vec3::Constant(-1.0));
}

TEST(StudyFile, ArraysMayMixIntegersAndFloats) {
  const StudyConfig cfg = parse("[controller]\nLambda = [10, 20.5, 30]\n");
  expect_vec_eq(cfg.controller.Lambda, vec3(10, 20.5, 30));
}

TEST(StudyFile, OverridingRobotKeepsOtherNominalParameters) {
  const StudyConfig cfg = parse("[robot]\ng = 1.62\n");
  const BipedParams nominal = table1_params();
  EXPECT_DOUBLE_EQ(cfg.robot.g, 1.62);
  expect_vec_eq(cfg.robot.m, nominal.m);
  expect_vec_eq(cfg.robot.d, nominal.d);
  EXPECT_DOUBLE_EQ(cfg.robot.L, nominal.L);
}

TEST(StudyFile, ScalarDirectionAppliesToAllGroups) {
  const StudyConfig cfg = parse("[perturbation]\nm = 0.4\nI = 0.3\nl = 0.1\nd = 0.05\ndirection = -1\n");
  EXPECT_EQ(cfg.perturbation.mode, UncertaintyMode::kModelError);
  expect_vec_eq(cfg.perturbation.errors.m, Vec5::Constant(-0.4));
  expect_vec_eq(cfg.perturbation.errors.I, Vec5::Constant(-0.3));
  expect_vec_eq(cfg.perturbation.errors.l, Vec5::Constant(-0.1));
  expect_vec_eq(cfg.perturbation.errors.d, Vec5::Constant(-0.05));
}

TEST(StudyFile, DirectionDefaultsToPlusOne) {
  const StudyConfig cfg = parse("[perturbation]\nm = 0.4\nI = 0.3\n");
  expect_vec_eq(cfg.perturbation.errors.m, Vec5::Constant(0.4));
  expect_vec_eq(cfg.perturbation.errors.I, Vec5::Constant(0.3));
  expect_vec_eq(cfg.perturbation.errors.l, Vec5::Zero());
}

TEST(StudyFile, DirectionTableMissingGroupsArePlusOne) {
  const StudyConfig cfg = parse("[perturbation]\nm = 0.4\nI = 0.3\nl = 0.1\nd = 0.05\n"
                                "[perturbation.direction]\nI = -1\nd = -1\n");
  expect_vec_eq(cfg.perturbation.errors.m, Vec5::Constant(0.4));
  expect_vec_eq(cfg.perturbation.errors.I, Vec5::Constant(-0.3));
  expect_vec_eq(cfg.perturbation.errors.l, Vec5::Constant(0.1));
  expect_vec_eq(cfg.perturbation.errors.d, Vec5::Constant(-0.05));
}

TEST(StudyFile, SignedErrorsPerLinkTimesTheDirection) {
  // Any point of a symmetric box: errors of both signs within a group, the direction multiplying
  // them; a relative error of -1 or below (a massless link) stays out of range.
  const StudyConfig cfg =
      parse("[perturbation]\nm = [0.4, -0.4, 0.0, -0.2, 0.1]\nl = [-0.1, 0.1, 0.0, 0.0, 0.0]\n"
            "direction = { l = -1 }\n");
  expect_vec_eq(cfg.perturbation.errors.m, vec5(0.4, -0.4, 0.0, -0.2, 0.1));
  expect_vec_eq(cfg.perturbation.errors.l, vec5(0.1, -0.1, 0.0, 0.0, 0.0));
  EXPECT_THROW(parse("[perturbation]\nm = [0.4, -1.0, 0.0, 0.0, 0.0]\n"), StudyError);
  EXPECT_THROW(parse("[perturbation]\nI = -1.0\n"), StudyError);
}

TEST(StudyFile, UncertaintyPartialOverrideKeepsOtherBounds) {
  const StudyConfig cfg = parse("[uncertainty]\nm = [0.4, 0.4, 0.2, 0.4, 0.4]\np_error = 0.005\n");
  expect_vec_eq(cfg.uncertainty.bound.m, vec5(0.4, 0.4, 0.2, 0.4, 0.4));
  expect_vec_eq(cfg.uncertainty.bound.I, Vec5::Constant(0.4));
  expect_vec_eq(cfg.uncertainty.bound.d, Vec5::Constant(0.1));
  expect_vec_eq(cfg.uncertainty.p_error_bound, Vec3::Constant(0.005));
  expect_vec_eq(cfg.uncertainty.p_dot_error_bound, Vec3::Zero());
}

TEST(StudyFile, CampaignDesignsAndLargeSeed) {
  const std::pair<const char*, SamplingDesign> designs[] = {{"random", SamplingDesign::kRandom},
                                                            {"lhs", SamplingDesign::kLatinHypercube},
                                                            {"sobol", SamplingDesign::kSobol},
                                                            {"corners", SamplingDesign::kCorners}};
  for (const auto& [name, design] : designs) {
    const StudyConfig cfg = parse(std::string("[campaign]\ndesign = \"") + name + "\"\n");
    EXPECT_EQ(cfg.campaign.design, design) << name;
    EXPECT_STREQ(to_string(cfg.campaign.design), name);
  }
  const StudyConfig cfg = parse("[campaign]\nseed = 9223372036854775807\n");
  EXPECT_EQ(cfg.campaign.seed, 9223372036854775807ull);
}

TEST(StudyFile, QuinticSubsetKeepsStructDefaults) {
  const StudyConfig cfg = parse("[reference]\nx_h = { end = 0.41 }\n");
  StudyConfig expected;
  expected.reference.x_h.end = 0.41;
  expect_config_eq(cfg, expected);
}

TEST(StudyFile, DottedKeysAreTheSameTable) {
  const StudyConfig cfg = parse("controller.Lambda = 12\nreference.y_h.start = 0.5\n");
  expect_vec_eq(cfg.controller.Lambda, Vec3::Constant(12.0));
  EXPECT_DOUBLE_EQ(cfg.reference.y_h.start, 0.5);
}

// --- Bad inputs --------------------------------------------------------------------------

struct BadInput {
  const char* name;    ///< test name suffix
  const char* snippet; ///< study file text
  const char* key;     ///< expected (dotted) key of the error
  const char* problem; ///< expected substring of the message
};

std::ostream& operator<<(std::ostream& os, const BadInput& b) {
  return os << b.name;
}

class StudyFileBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(StudyFileBadInput, ErrorNamesFileAndKey) {
  const BadInput& bad = GetParam();
  const StudyError e = parse_error(bad.snippet);
  const std::string what = e.what();
  EXPECT_EQ(e.file(), kFile);
  EXPECT_EQ(e.key(), bad.key) << what;
  EXPECT_EQ(what.rfind(std::string(kFile) + ": key '" + bad.key + "': ", 0), 0u) << what;
  EXPECT_NE(what.find(bad.problem), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

const BadInput kBadInputs[] = {
    // unknown keys and sections
    {"UnknownKey", "[controller]\nLamda = 20\n", "controller.Lamda", "unknown key"},
    // A misspelt key is reported as itself, with the closest allowed key, before the checks of
    // its section: here the check that encoder_counts needs control_rate (issue #29).
    {"MisspeltKeyBeforeTheSectionsChecks", "[implementation]\ncontol_rate = 1000\nencoder_counts = 4096\n",
     "implementation.contol_rate", "unknown key (did you mean control_rate? allowed:"},
    {"MisspeltKeySuggestion", "[controller]\nLamda = 20\n", "controller.Lamda", "did you mean Lambda?"},
    {"EncoderCountsBelow256", "[implementation]\ncontrol_rate = 1000\nencoder_counts = 17\n",
     "implementation.encoder_counts", "for a resolution in bits use encoder_bits = [17, 17, 17, 17, 17]"},
    {"EncoderCountsAndBits",
     "[implementation]\ncontrol_rate = 1000\nencoder_counts = 4096\nencoder_bits = 12\n",
     "implementation.encoder_bits", "as encoder_counts or as encoder_bits, got both for theta_1"},
    {"EncoderBitsNeedSampling", "[implementation]\nencoder_bits = 12\n", "implementation.encoder_bits",
     "needs sampled-data control"},
    {"UnknownSection", "[controler]\nLambda = 20\n", "controler", "unknown section"},
    {"UnknownTopLevelKey", "name = \"x\"\n", "name", "unknown key"},
    {"UnknownQuinticKey", "[reference]\nx_h = { begin = 0.3 }\n", "reference.x_h.begin", "unknown key"},
    {"UnknownReferenceTable", "[reference.z_h]\nstart = 0\n", "reference.z_h", "unknown section"},
    {"UnknownCampaignKey", "[campaign]\nsample = 10\n", "campaign.sample", "unknown key"},
    {"UnknownUncertaintyKey", "[uncertainty]\ng = 0.1\n", "uncertainty.g", "unknown key"},
    {"UnknownDirectionGroup", "[perturbation]\ndirection = { m = 1, g = 1 }\n", "perturbation.direction.g",
     "unknown key"},
    // wrong types
    {"StringForVector", "[controller]\nLambda = \"20\"\n", "controller.Lambda",
     "expected a number or an array of 3 numbers, got string"},
    {"StringInArray", "[controller]\neta = [1, 2, \"3\", 4, 5]\n", "controller.eta",
     "element 3 of 5: expected a number, got string"},
    {"StringForNumber", "[reference]\nduration = \"0.1\"\n", "reference.duration", "expected a number"},
    {"IntegerForBool", "[controller]\nalpha_from_epsilon = 1\n", "controller.alpha_from_epsilon",
     "expected a boolean, got integer"},
    {"NumberForString", "[study]\nname = 3\n", "study.name", "expected a string, got integer"},
    {"NumberForEnum", "[controller]\nswitching = 1\n", "controller.switching", "expected a string"},
    {"FloatForInteger", "[integrator]\nmax_steps = 1e6\n", "integrator.max_steps", "expected an integer"},
    {"FractionalSamples", "[campaign]\nsamples = 1.5\n", "campaign.samples",
     "expected an integer, got floating"},
    {"FloatThreads", "[campaign]\nthreads = 4.0\n", "campaign.threads", "expected an integer"},
    {"SectionNotTable", "controller = 3\n", "controller", "expected a table, got integer"},
    {"QuinticNotTable", "[reference]\nx_h = [0.29, 0.39]\n", "reference.x_h", "expected a table, got array"},
    {"DateForNumber", "[robot]\ng = 1979-05-27\n", "robot.g", "expected a number"},
    {"FloatDirection", "[perturbation]\ndirection = 1.0\n", "perturbation.direction", "+1 or -1"},
    // wrong array length
    {"ShortVec3", "[controller]\nLambda = [20, 20]\n", "controller.Lambda", "got an array of 2"},
    {"LongVec5", "[robot]\nm = [1, 2, 3, 4, 5, 6]\n", "robot.m", "array of 5 numbers, got an array of 6"},
    {"UncertaintyBoundShort", "[uncertainty]\nl = [0.1, 0.1]\n", "uncertainty.l", "got an array of 2"},
    {"Vec3GivenFive", "[initial]\np_error = [0, 0, 0, 0, 0]\n", "initial.p_error", "got an array of 5"},
    // out of range
    {"NegativeMass", "[robot]\nm = -2.23\n", "robot.m", "must be in [0.001, 1000], got -2.23"},
    {"NegativeMassElement", "[robot]\nm = [2.23, 5.28, -14.79, 5.28, 2.23]\n", "robot.m",
     "element 3 of 5: must be in [0.001, 1000], got -14.79"},
    {"ZeroInertia", "[robot]\nI = 0\n", "robot.I", "must be in [1e-06, 100]"},
    {"NegativeComOffset", "[robot]\nd = -0.1\n", "robot.d", "must be in [0, 5]"},
    {"ComOffsetBeyondLength", "[robot]\nd = [0.1, 0.1, 0.6, 0.1, 0.1]\n", "robot.d",
     "element 3 of 5: must be <= l"},
    {"ZeroStepLength", "[robot]\nL = 0\n", "robot.L", "must be in [0.01, 5]"},
    {"ErrorMagnitudeOne", "[perturbation]\nm = 1.0\n", "perturbation.m", "must be in (-1, 1), got 1"},
    {"ErrorMinusOne", "[perturbation]\nI = [0.1, -1.0, 0, 0, 0]\n", "perturbation.I",
     "must be in (-1, 1), got -1"},
    {"DirectionZero", "[perturbation]\ndirection = 0\n", "perturbation.direction", "must be +1 or -1, got 0"},
    {"DirectionTableTwo", "[perturbation.direction]\nl = 2\n", "perturbation.direction.l",
     "must be +1 or -1"},
    {"LambdaZero", "[controller]\nLambda = 0\n", "controller.Lambda", "must be in (0, 1000], got 0"},
    {"LambdaNegativeElement", "[controller]\nLambda = [20, -1, 20]\n", "controller.Lambda",
     "element 2 of 3: must be in (0, 1000], got -1"},
    {"LambdaNan", "[controller]\nLambda = nan\n", "controller.Lambda", "must be in (0, 1000]"},
    {"EpsilonZero", "[controller]\nepsilon = [0.01, 0.01, 0]\n", "controller.epsilon",
     "must be in [1e-06, 10]"},
    {"NegativeSigma", "[controller]\nsigma = -1\n", "controller.sigma", "must be in [0, 10000]"},
    {"NegativeEta", "[controller]\neta = -1\n", "controller.eta", "must be in [0, 10000]"},
    {"KMinZero", "[controller]\nk_min = 0\n", "controller.k_min", "must be in (0, 2]"},
    {"LoadShareZero", "[controller]\nmin_load_share = 0\n", "controller.min_load_share",
     "must be in (0, 0.5)"},
    {"LoadShareHalf", "[controller]\nmin_load_share = 0.5\n", "controller.min_load_share",
     "must be in (0, 0.5)"},
    {"AlphaSafetyOne", "[controller]\nalpha_safety = 1\n", "controller.alpha_safety", "must be in (1, 100]"},
    {"InfiniteInitialError", "[initial]\np_dot_error = inf\n", "initial.p_dot_error", "must be in [-10, 10]"},
    {"ZeroDuration", "[reference]\nduration = 0\n", "reference.duration", "must be in (0, 10]"},
    {"QuinticNan", "[reference]\ntheta_3 = { a_end = nan }\n", "reference.theta_3.a_end",
     "must be in [-10000, 10000]"},
    {"ZeroTolerance", "[integrator]\nabs_tol = 0\n", "integrator.abs_tol", "must be in [1e-15, 1]"},
    {"ZeroMaxSteps", "[integrator]\nmax_steps = 0\n", "integrator.max_steps", "must be in [1, 1e+12], got 0"},
    {"OutputStepBeyondDuration", "[reference]\nduration = 0.1\n[integrator]\ndt_output = 0.2\n",
     "integrator.dt_output", "must be <= reference.duration = 0.1, got 0.2"},
    // dt_output = 1e-9 once ended in std::bad_alloc: the row count is bounded and named.
    {"TooManyOutputRows", "[integrator]\ndt_output = 1e-9\n", "integrator.dt_output",
     "gives 100000001 output rows over reference.duration = 0.1 s, more than integrator.max_output_rows = "
     "1000000"},
    {"RowBoundFromTheStudy", "[integrator]\ndt_output = 1e-6\nmax_output_rows = 100000\n",
     "integrator.dt_output", "gives 100001 output rows"},
    {"ZeroMaxOutputRows", "[integrator]\nmax_output_rows = 0\n", "integrator.max_output_rows",
     "must be in [1, 1e+07], got 0"},
    {"UncertaintyBoundOne", "[uncertainty]\nm = 1.0\n", "uncertainty.m", "must be in [0, 1), got 1"},
    {"UncertaintyBoundNegative", "[uncertainty]\nI = -0.1\n", "uncertainty.I", "must be in [0, 1), got -0.1"},
    {"UncertaintyBoundNegativeElement", "[uncertainty]\nd = [0.1, 0.1, -0.05, 0.1, 0.1]\n", "uncertainty.d",
     "element 3 of 5: must be in [0, 1), got -0.05"},
    {"NegativeInitialErrorBound", "[uncertainty]\np_error = [0, -0.01, 0]\n", "uncertainty.p_error",
     "element 2 of 3: must be in [0, 1], got -0.01"},
    {"NegativeInitialRateBound", "[uncertainty]\np_dot_error = -1\n", "uncertainty.p_dot_error",
     "must be in [0, 10], got -1"},
    {"ZeroSamples", "[campaign]\nsamples = 0\n", "campaign.samples", "must be > 0, got 0"},
    {"EpsilonWithoutDelta", "[campaign]\ntarget_epsilon = 0.01\n", "campaign.target_delta",
     "missing: must be given together with campaign.target_epsilon"},
    {"DeltaWithoutEpsilon", "[campaign]\ntarget_delta = 0.01\n", "campaign.target_epsilon",
     "missing: must be given together with campaign.target_delta"},
    {"EpsilonOne", "[campaign]\ntarget_epsilon = 1\ntarget_delta = 0.01\n", "campaign.target_epsilon",
     "must be in (0, 1), got 1"},
    {"DeltaZero", "[campaign]\ntarget_epsilon = 0.01\ntarget_delta = 0\n", "campaign.target_delta",
     "must be in (0, 1), got 0"},
    {"NegativeSeed", "[campaign]\nseed = -1\n", "campaign.seed", "must be >= 0, got -1"},
    {"NegativeThreads", "[campaign]\nthreads = -2\n", "campaign.threads", "must be >= 0, got -2"},
    {"ThreadsBeyondInt", "[campaign]\nthreads = 3000000000\n", "campaign.threads",
     "must be in [-2147483648, 2147483647], got 3000000000"},
    {"ZeroBlock", "[campaign]\nblock = 0\n", "campaign.block", "must be > 0, got 0"},
    {"ZeroMuLimit", "[campaign]\nmu_limit = 0\n", "campaign.mu_limit", "must be > 0, got 0"},
    {"NegativeWorstCaseStarts", "[campaign]\nworst_case_starts = -1\n", "campaign.worst_case_starts",
     "must be >= 0, got -1"},
    {"NegativeWorstCaseEvaluations", "[campaign]\nworst_case_evaluations = -3\n",
     "campaign.worst_case_evaluations", "must be >= 0, got -3"},
    // bad enum strings
    {"BadDistribution", "[controller]\ndistribution = \"lsq\"\n", "controller.distribution",
     "\"pseudo_inverse\", \"friction_optimal\", \"min_actuator_torque\", got \"lsq\""},
    {"BadSwitching", "[controller]\nswitching = \"sat\"\n", "controller.switching",
     "must be one of \"tanh\", \"sign\", got \"sat\""},
    {"BadMode", "[perturbation]\nmode = \"model\"\n", "perturbation.mode",
     "\"model_error\", \"plant_variation\""},
    {"BadStepper", "[integrator]\nstepper = \"euler\"\n", "integrator.stepper",
     "\"dopri5\", \"cash_karp\", \"fehlberg78\", \"rosenbrock4\", \"rk4\""},
    {"BadUncertaintyMode", "[uncertainty]\nmode = \"both\"\n", "uncertainty.mode",
     "\"model_error\", \"plant_variation\""},
    {"BadSide", "[uncertainty]\nside = \"two_sided\"\n", "uncertainty.side",
     "must be one of \"symmetric\", \"one_sided\", got \"two_sided\""},
    {"BadDesign", "[campaign]\ndesign = \"halton\"\n", "campaign.design",
     "must be one of \"random\", \"lhs\", \"sobol\", \"corners\", got \"halton\""},
    {"NumberForDesign", "[campaign]\ndesign = 1\n", "campaign.design", "expected a string, got integer"},
};

INSTANTIATE_TEST_SUITE_P(All, StudyFileBadInput, ::testing::ValuesIn(kBadInputs),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

TEST(StudyFile, MessageFormatMatchesTheDocumentedExample) {
  const StudyError e = parse_error("[controller]\nLambda = -3\n");
  EXPECT_STREQ(e.what(), "bad.toml: key 'controller.Lambda': must be in (0, 1000], got -3");
  EXPECT_EQ(e.problem(), "must be in (0, 1000], got -3");
}

TEST(StudyFile, UnknownKeyListsTheAllowedKeys) {
  const StudyError e = parse_error("[initial]\np_err = 0\n");
  EXPECT_NE(std::string(e.what()).find("allowed: p_error, p_dot_error"), std::string::npos) << e.what();
}

TEST(StudyFile, CampaignUnknownKeyListsTheAllowedKeys) {
  const StudyError e = parse_error("[campaign]\nthread = 2\n");
  EXPECT_NE(
      std::string(e.what()).find("allowed: samples, target_epsilon, target_delta, seed, design, threads, "
                                 "block, mu_limit, worst_case_starts, worst_case_evaluations"),
      std::string::npos)
      << e.what();
}

TEST(StudyFile, InvalidTomlGivesOneLineWithPosition) {
  const StudyError e = parse_error("[controller]\nLambda =\n");
  const std::string what = e.what();
  EXPECT_EQ(e.file(), kFile);
  EXPECT_TRUE(e.key().empty());
  EXPECT_EQ(what.rfind("bad.toml: invalid TOML: ", 0), 0u) << what;
  EXPECT_NE(what.find("line 2"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

TEST(StudyFile, DuplicateKeyIsInvalidToml) {
  const std::string what = parse_error("[controller]\nk_min = 0.5\nk_min = 0.6\n").what();
  EXPECT_NE(what.find("invalid TOML"), std::string::npos) << what;
  EXPECT_NE(what.find("line 3"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

// --- Files -------------------------------------------------------------------------------

TEST(StudyFile, LoadStoresPathAndText) {
  const std::string path = write_temp_file("study_file_full.toml", kFullStudy);
  const StudyConfig cfg = load_study(path);
  EXPECT_EQ(cfg.source_path, path);
  EXPECT_EQ(cfg.source_text, kFullStudy);
  expect_config_eq(cfg, parse(kFullStudy));
}

TEST(StudyFile, LoadErrorsNameThePath) {
  const std::string path = write_temp_file("study_file_bad.toml", "[robot]\nm = -1\n");
  try {
    load_study(path);
    FAIL() << "no StudyError";
  } catch (const StudyError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.key(), "robot.m");
    EXPECT_EQ(std::string(e.what()).rfind(path + ": key 'robot.m': ", 0), 0u) << e.what();
  }
}

TEST(StudyFile, MissingFileIsAStudyError) {
  const std::string path = "/nonexistent/dir/study.toml";
  try {
    load_study(path);
    FAIL() << "no StudyError";
  } catch (const StudyError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_TRUE(e.key().empty());
    EXPECT_EQ(std::string(e.what()).rfind(path + ": cannot open file", 0), 0u) << e.what();
  }
}

TEST(StudyFile, ShippedStudiesAreValid) {
  const std::filesystem::path dir = std::filesystem::path(BIPEDMC_SOURCE_DIR) / "studies";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no " << dir;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_study(entry.path().string())) << entry.path();
  }
}

} // namespace
} // namespace bipedmc
