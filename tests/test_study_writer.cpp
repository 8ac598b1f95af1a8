// io/study_writer.hpp: parse_study(format_study_toml(s)) reproduces every field of s, bit for bit.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/study_equality.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"
#include "study_test_util.hpp"

namespace {

using namespace bipedmc;

/// Writes, re-reads and compares; also checks that writing the re-read study gives the same text.
void expect_round_trip(const StudyConfig& s, const std::string& label) {
  const std::string text = format_study_toml(s, "round trip of " + label);
  StudyConfig back;
  ASSERT_NO_THROW(back = parse_study(text, label + " (written)")) << text;
  // Every described setting, doubles bitwise (config/study_equality.hpp).
  for (const auto& d : setting_differences(s, back))
    ADD_FAILURE() << label << ": " << d << "\n" << text;
  EXPECT_EQ(format_study_toml(back, "round trip of " + label), text);
}

TEST(StudyWriter, EveryShippedStudyRoundTripsBitwise) {
  const std::filesystem::path dir = std::filesystem::path(BIPEDMC_SOURCE_DIR) / "studies";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    expect_round_trip(load_study(entry.path().string()), entry.path().filename().string());
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(StudyWriter, DefaultsRoundTrip) {
  const StudyConfig defaults; // default members (StudyConfig{} trips a GCC 12 false -Wmaybe-uninitialized)
  expect_round_trip(defaults, "defaults");
}

/// Every field away from its default, with awkward values; optional keys all present.
StudyConfig awkward_study() {
  StudyConfig s;
  s.name = "quote \" backslash \\ tab \t newline \n unicode \xc3\xa9 bell \x07";
  s.description = "";
  s.controller.Lambda = Vec3(0.1 + 0.2, 1.0 / 3.0, std::nextafter(1e3, 0.0)); // just inside (0, 1e3]
  s.controller.sigma = Vec3(0.0, 5e-324, 1e4); // zero, the smallest subnormal, the largest allowed
  s.controller.eta << 1e-17, 2.0 / 3.0, 60.0, std::nextafter(10.0, 11.0), 0.0;
  s.controller.k_min = 2.0;
  s.controller.switching = Switching::kSign;
  s.controller.distribution = TorqueDistribution::kMinActuatorTorque;
  s.controller.min_load_share = 5e-324; // the smallest value in (0, 0.5)
  s.perturbation.mode = UncertaintyMode::kPlantVariation;
  s.perturbation.errors.m << -0.4, -0.0, -0.1, -0.3, -0.2; // direction -1 with a zero magnitude
  s.perturbation.errors.l << 0.1, 0.0, 0.05, 0.1, 0.1;
  s.reference.theta_3.v_end = -0.35;
  s.initial.p_error = Vec3(-1e-3, 0.0, 2e-3);
  s.integrator.stepper = "rk4"; // switching = "sign" needs the fixed-step stepper
  s.integrator.max_steps = 123456789012L;
  s.uncertainty.side = BoundSide::kOneSided;
  s.uncertainty.p_dot_error_bound = Vec3(0.01, 0.02, 0.03);
  s.campaign.target_epsilon = 0.01;
  s.campaign.target_delta = 1e-6;
  s.campaign.seed = static_cast<unsigned long long>(std::numeric_limits<std::int64_t>::max());
  s.campaign.design = SamplingDesign::kSobol;
  s.design.samples = 7;
  s.design.reference_points = 2;
  s.design.eta_margin = 1.0;
  s.design.k_min_margin = 1.0;
  s.design.nu_target = 0.999999;
  s.design.keep_sigma = true;
  s.tune.design = GainDesign::kGrid;
  s.tune.grid_points = 4;
  s.tune.log_spacing = true;
  s.tune.include_base = false;
  s.tune.sigma_scale = {0.5, 2.0};
  s.tune.epsilon_scale = {1.0 / 3.0, 1.0 / 3.0};
  s.tune.seed = 99;
  s.tune.tracking_scale = Vec3(1e-3, 2e-3, 5e-3);
  s.tune.mu_max = 0.35;
  s.tune.tau_max = 120.5;
  s.tune.max_failures = 3;
  s.tune.require_lyapunov = true;
  s.tune.nu_design_max = 0.95;
  s.tune.objective = "mu_worst";
  s.tune.pareto = {"e_q99", "chattering", "failures"};
  s.requirements.max_abs_e = Vec3(0.0, 1.0 / 3.0, 5e-324); // a zero entry of a given vector is written
  s.requirements.max_abs_e_fraction = Vec3(0.5, 0.0, 0.0);
  s.requirements.mu_available = 0.1 + 0.2;
  s.requirements.min_normal_force = -0.0; // "at least zero" is given (not given is -inf)
  s.requirements.peak_tau << 0.0, 150.0, 150.5, 1e300, 0.0, 1.0;
  s.requirements.nu_below_one = s.requirements.alpha_margin = s.requirements.contact_kept = true;
  s.requirements.yield = 0.999999;
  s.requirements.confidence = 0.5;
  s.compare.tolerance = "mu_required=2%, all=0.5"; // [compare] is written only when given
  return s;
}

TEST(StudyWriter, AwkwardValuesRoundTrip) {
  expect_round_trip(awkward_study(), "awkward");
}

/// The keys the reader allows in `section` ("" for the root), as a set.
std::set<std::string> allowed_keys(const std::string& section) {
  const std::vector<std::string> keys = test::allowed_keys(section);
  return {keys.begin(), keys.end()};
}

TEST(StudyWriter, WritesExactlyTheKeysTheReaderAllows) {
  // Drift guard: a key added to a reader but not to the writer (or the other way) fails here.
  const std::string text = format_study_toml(awkward_study());
  std::map<std::string, std::set<std::string>> written;
  std::string section;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      written[""].insert(section);
      continue;
    }
    written[section].insert(line.substr(0, line.find(' ')));
  }
  EXPECT_EQ(written[""], allowed_keys(""));
  for (const auto& [name, keys] : written) {
    if (name.empty()) continue;
    EXPECT_EQ(keys, allowed_keys(name)) << "[" << name << "]";
  }
}

TEST(StudyWriter, ADefaultRequirementsSectionIsNotWritten) {
  // A study without requirements is written as before [requirements] existed: the design and
  // tune outputs of such a study are unchanged.  A false boolean or an all-zero vector of that
  // section is "not given".
  StudyConfig s;
  EXPECT_EQ(format_study_toml(s).find("[requirements]"), std::string::npos);
  s.requirements.contact_kept = true;
  const std::string text = format_study_toml(s);
  EXPECT_NE(text.find("[requirements]\ncontact_kept = true\n"), std::string::npos) << text;
  expect_round_trip(s, "contact_kept");
}

TEST(StudyWriter, ShortestFloats) {
  EXPECT_EQ(format_toml_float(30.0), "30.0");
  EXPECT_EQ(format_toml_float(0.1), "0.1");
  EXPECT_EQ(format_toml_float(1e-7), "1e-07");
  EXPECT_EQ(format_toml_float(123456789.0), "123456789.0");
  EXPECT_EQ(format_toml_float(1e20), "1e+20");
  EXPECT_EQ(format_toml_float(-2.5), "-2.5");
  EXPECT_EQ(format_toml_float(-0.0), "-0.0");
  EXPECT_EQ(format_toml_float(0.1 + 0.2), "0.30000000000000004");
  EXPECT_THROW(format_toml_float(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(StudyWriter, AGroupOfBothSignsIsWrittenSignedLinkByLink) {
  // A point of a symmetric box (a searched worst point, a margin's failing point) has errors of
  // both signs within a group: written signed under direction +1, read back bit for bit (-0.0
  // included), while one-signed groups keep their magnitudes and direction.
  StudyConfig mixed;
  mixed.perturbation.errors.I << 0.1, -0.1, -0.0, 0.0, 0.39999999999999997;
  mixed.perturbation.errors.m << -0.4, -0.0, -0.1, -0.3, -0.2;
  expect_round_trip(mixed, "mixed signs");
  const std::string text = format_study_toml(mixed);
  EXPECT_NE(text.find("I = [0.1, -0.1, -0.0, 0.0, 0.39999999999999997]"), std::string::npos) << text;
  EXPECT_NE(text.find("m = [0.4, 0.0, 0.1, 0.3, 0.2]"), std::string::npos) << text;
  EXPECT_NE(text.find("direction = { m = -1, I = 1, l = 1, d = 1 }"), std::string::npos) << text;
}

TEST(StudyWriter, UnrepresentableStudiesAreRefused) {
  StudyConfig half;
  half.campaign.target_epsilon = 0.1;
  EXPECT_THROW(format_study_toml(half), std::invalid_argument);
}

TEST(StudyWriter, HeaderIsComments) {
  const StudyConfig defaults; // StudyConfig{} trips a GCC 12 false -Wmaybe-uninitialized
  const std::string text = format_study_toml(defaults, "line one\n\nline three");
  EXPECT_EQ(text.rfind("# line one\n#\n# line three\n\n[study]\n", 0), 0u) << text;
}

} // namespace
