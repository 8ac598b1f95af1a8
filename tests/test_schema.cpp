// One description of every setting (base/describe.hpp): `bipedmc schema` is the README's
// schema, and every key the reader accepts is written, documented and compared.
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_test_util.hpp"
#include "config/study_equality.hpp"
#include "io/study_file.hpp"
#include "io/study_schema.hpp"
#include "io/study_writer.hpp"
#include "study_test_util.hpp"

namespace {

using namespace bipedmc;
using test::allowed_keys;

constexpr const char* kBegin = "<!-- schema:begin -->\n";
constexpr const char* kEnd = "<!-- schema:end -->";

/// Every dotted key the reader accepts ("robot.m", "reference.x_h.start", ...).
std::vector<std::string> accepted_keys() {
  std::vector<std::string> out;
  for (const std::string& section : allowed_keys("")) {
    for (const std::string& key : allowed_keys(section)) {
      const std::vector<std::string> nested = allowed_keys(section + "." + key);
      if (nested.empty()) out.push_back(section + "." + key);
      for (const std::string& sub : nested)
        out.push_back(section + "." + key + "." + sub);
    }
  }
  return out;
}

TEST(Schema, ReadmeHoldsTheGeneratedSchema) {
  const std::string readme = bipedmc::test::slurp(std::string(BIPEDMC_SOURCE_DIR) + "/README.md");
  const auto begin = readme.find(kBegin);
  const auto end = readme.find(kEnd);
  ASSERT_NE(begin, std::string::npos) << "README.md has no " << kBegin;
  ASSERT_NE(end, std::string::npos) << "README.md has no " << kEnd;
  const std::string in_readme =
      readme.substr(begin + std::string(kBegin).size(), end - begin - std::string(kBegin).size());
  const bipedmc::test::CliRun run = bipedmc::test::run("schema");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_EQ(run.output, format_study_schema());
  EXPECT_EQ(in_readme, run.output)
      << "README.md is out of date: paste the output of `bipedmc schema` between the "
         "schema markers";
}

TEST(Schema, EveryAcceptedKeyIsWrittenDocumentedAndCompared) {
  const std::vector<std::string> keys = accepted_keys();
  ASSERT_GE(keys.size(), 100u); // 100 keys today
  StudyConfig s;                // tune.mu_max and tau_max are written only when given
  s.tune.mu_max = 0.3;
  s.tune.tau_max = 100.0;
  s.campaign.target_epsilon = 0.01;
  s.campaign.target_delta = 0.01;
  s.requirements.max_abs_e = Vec3(1e-3, 1e-3, 1e-2); // [requirements] keys are written only when given
  s.requirements.max_abs_e_fraction = Vec3::Constant(1.0);
  s.requirements.mu_available = 0.4;
  s.requirements.min_normal_force = 10.0;
  s.requirements.peak_tau = Vec6::Constant(150.0);
  s.requirements.nu_below_one = s.requirements.alpha_margin = s.requirements.contact_kept = true;
  s.requirements.yield = 0.99;
  s.requirements.confidence = 0.95;
  s.compare.tolerance = "mu_required=2%"; // [compare] is written only when given
  const std::string written = format_study_toml(s);
  const std::string schema = format_study_schema();
  std::set<std::string> compared;
  for (const SettingValue& v : setting_values(s))
    compared.insert(v.key.substr(0, v.key.find('[')));
  std::string section;
  for (const std::string& key : keys) {
    const auto dot = key.find('.');
    const std::string table = key.substr(0, dot), rest = key.substr(dot + 1);
    const std::string leaf = rest.substr(0, rest.find('.'));
    // Written: a `key = ` line in its [section] (nested keys inside their inline table).
    const auto at = written.find("[" + table + "]\n");
    ASSERT_NE(at, std::string::npos) << key;
    const auto next = written.find("\n[", at + 1);
    const std::string body = written.substr(at, next == std::string::npos ? std::string::npos : next - at);
    EXPECT_NE(body.find("\n" + leaf + " = "), std::string::npos) << key << " is not written";
    if (rest != leaf) {
      EXPECT_NE(body.find(rest.substr(leaf.size() + 1) + " = "), std::string::npos) << key;
    }
    // Documented: a row of its section's table.
    const auto heading = schema.find("### [" + table + "]\n");
    ASSERT_NE(heading, std::string::npos) << key;
    const auto heading_end = schema.find("\n### ", heading + 1);
    const std::string rows = schema.substr(heading, heading_end - heading);
    const bool direction_group = rest.rfind("direction.", 0) == 0; // the one row of `direction`
    EXPECT_NE(rows.find("| `" + (direction_group ? leaf : rest) + "` |"), std::string::npos)
        << key << " is not documented";
    // Compared: a setting of the equality archive.  perturbation.direction is the sign of the
    // signed errors perturbation.{m, I, l, d}, compared bitwise with them.
    if (key == "perturbation.direction" || key.rfind("perturbation.direction.", 0) == 0) continue;
    EXPECT_EQ(compared.count(key) + compared.count(key + ".lo"), 1u) << key << " is not compared";
  }
}

TEST(Schema, EqualityNoticesEverySetting) {
  // Changing any one described number is a difference (doubles bitwise: -0.0 differs from 0.0).
  const StudyConfig a;
  StudyConfig b;
  b.reference.theta_3.a_end = -b.reference.theta_3.a_end;
  b.tune.tau_max = 1.0;
  b.perturbation.errors.d[4] = -0.0;
  const std::vector<std::string> d = setting_differences(a, b);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].rfind("perturbation.d[4]: ", 0), 0u) << d[0];
  EXPECT_EQ(d[1].rfind("reference.theta_3.a_end: ", 0), 0u) << d[1];
  EXPECT_EQ(d[2].rfind("tune.tau_max: ", 0), 0u) << d[2];
  const StudyConfig defaults; // StudyConfig{} trips a GCC 12 false -Wmaybe-uninitialized
  EXPECT_TRUE(setting_differences(a, defaults).empty());
}

} // namespace
