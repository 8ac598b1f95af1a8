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

#include "io/study_file.hpp"
#include "io/study_writer.hpp"

namespace {

using namespace bipedmc;

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Every field of two studies (source_path and source_text excepted), doubles bitwise.
class FieldComparer {
public:
  void number(const std::string& name, double a, double b) {
    if (bits(a) != bits(b)) fail(name, a, b);
  }
  template <int N>
  void vec(const std::string& name, const Eigen::Matrix<double, N, 1>& a,
           const Eigen::Matrix<double, N, 1>& b) {
    for (int i = 0; i < N; ++i)
      number(name + "[" + std::to_string(i) + "]", a[i], b[i]);
  }
  template <typename T> void equal(const std::string& name, const T& a, const T& b) {
    if (!(a == b)) differences.push_back(name);
  }
  void quintic(const std::string& name, const QuinticBoundary& a, const QuinticBoundary& b) {
    number(name + ".start", a.start, b.start);
    number(name + ".end", a.end, b.end);
    number(name + ".v_start", a.v_start, b.v_start);
    number(name + ".v_end", a.v_end, b.v_end);
    number(name + ".a_start", a.a_start, b.a_start);
    number(name + ".a_end", a.a_end, b.a_end);
  }
  void errors(const std::string& name, const RelativeErrors& a, const RelativeErrors& b) {
    vec(name + ".m", a.m, b.m);
    vec(name + ".I", a.I, b.I);
    vec(name + ".l", a.l, b.l);
    vec(name + ".d", a.d, b.d);
  }

  void study(const StudyConfig& a, const StudyConfig& b) {
    equal("name", a.name, b.name);
    equal("description", a.description, b.description);
    vec("robot.m", a.robot.m, b.robot.m);
    vec("robot.I", a.robot.I, b.robot.I);
    vec("robot.l", a.robot.l, b.robot.l);
    vec("robot.d", a.robot.d, b.robot.d);
    number("robot.g", a.robot.g, b.robot.g);
    number("robot.L", a.robot.L, b.robot.L);
    equal("perturbation.mode", a.perturbation.mode, b.perturbation.mode);
    errors("perturbation.errors", a.perturbation.errors, b.perturbation.errors);
    const ControllerConfig &c = a.controller, &d = b.controller;
    vec("controller.Lambda", c.Lambda, d.Lambda);
    vec("controller.alpha", c.alpha, d.alpha);
    vec("controller.sigma", c.sigma, d.sigma);
    vec("controller.eta", c.eta, d.eta);
    vec("controller.epsilon", c.epsilon, d.epsilon);
    number("controller.k_min", c.k_min, d.k_min);
    equal("controller.switching", c.switching, d.switching);
    equal("controller.alpha_from_epsilon", c.alpha_from_epsilon, d.alpha_from_epsilon);
    number("controller.alpha_safety", c.alpha_safety, d.alpha_safety);
    equal("controller.distribution", c.distribution, d.distribution);
    number("controller.min_load_share", c.min_load_share, d.min_load_share);
    number("reference.duration", a.reference.duration, b.reference.duration);
    quintic("reference.x_h", a.reference.x_h, b.reference.x_h);
    quintic("reference.y_h", a.reference.y_h, b.reference.y_h);
    quintic("reference.theta_3", a.reference.theta_3, b.reference.theta_3);
    vec("initial.p_error", a.initial.p_error, b.initial.p_error);
    vec("initial.p_dot_error", a.initial.p_dot_error, b.initial.p_dot_error);
    equal("integrator.stepper", a.integrator.stepper, b.integrator.stepper);
    number("integrator.abs_tol", a.integrator.abs_tol, b.integrator.abs_tol);
    number("integrator.rel_tol", a.integrator.rel_tol, b.integrator.rel_tol);
    number("integrator.dt_output", a.integrator.dt_output, b.integrator.dt_output);
    number("integrator.dt_fixed", a.integrator.dt_fixed, b.integrator.dt_fixed);
    equal("integrator.max_steps", a.integrator.max_steps, b.integrator.max_steps);
    equal("uncertainty.mode", a.uncertainty.mode, b.uncertainty.mode);
    equal("uncertainty.side", a.uncertainty.side, b.uncertainty.side);
    errors("uncertainty.bound", a.uncertainty.bound, b.uncertainty.bound);
    vec("uncertainty.p_error", a.uncertainty.p_error_bound, b.uncertainty.p_error_bound);
    vec("uncertainty.p_dot_error", a.uncertainty.p_dot_error_bound, b.uncertainty.p_dot_error_bound);
    const CampaignConfig &k = a.campaign, &l = b.campaign;
    equal("campaign.samples", k.samples, l.samples);
    number("campaign.target_epsilon", k.target_epsilon, l.target_epsilon);
    number("campaign.target_delta", k.target_delta, l.target_delta);
    equal("campaign.seed", k.seed, l.seed);
    equal("campaign.design", k.design, l.design);
    equal("campaign.threads", k.threads, l.threads);
    equal("campaign.block", k.block, l.block);
    number("campaign.mu_limit", k.mu_limit, l.mu_limit);
    equal("campaign.worst_case_starts", k.worst_case_starts, l.worst_case_starts);
    equal("campaign.worst_case_evaluations", k.worst_case_evaluations, l.worst_case_evaluations);
    const DesignConfig &g = a.design, &h = b.design;
    equal("design.samples", g.samples, h.samples);
    equal("design.reference_points", g.reference_points, h.reference_points);
    equal("design.worst_case_evaluations", g.worst_case_evaluations, h.worst_case_evaluations);
    number("design.eta_margin", g.eta_margin, h.eta_margin);
    number("design.k_min_margin", g.k_min_margin, h.k_min_margin);
    number("design.nu_target", g.nu_target, h.nu_target);
    equal("design.keep_sigma", g.keep_sigma, h.keep_sigma);
    const TuneConfig &x = a.tune, &y = b.tune;
    equal("tune.design", x.design, y.design);
    equal("tune.gain_sets", x.gain_sets, y.gain_sets);
    equal("tune.grid_points", x.grid_points, y.grid_points);
    equal("tune.log_spacing", x.log_spacing, y.log_spacing);
    equal("tune.include_base", x.include_base, y.include_base);
    const std::pair<const char*, ScaleRange TuneConfig::*> scales[] = {
        {"lambda_scale", &TuneConfig::lambda_scale},
        {"sigma_scale", &TuneConfig::sigma_scale},
        {"eta_scale", &TuneConfig::eta_scale},
        {"epsilon_scale", &TuneConfig::epsilon_scale},
        {"alpha_scale", &TuneConfig::alpha_scale}};
    for (const auto& [key, range] : scales) {
      number(std::string("tune.") + key + ".lo", (x.*range).lo, (y.*range).lo);
      number(std::string("tune.") + key + ".hi", (x.*range).hi, (y.*range).hi);
    }
    equal("tune.seed", x.seed, y.seed);
    equal("tune.samples", x.samples, y.samples);
    vec("tune.tracking_scale", x.tracking_scale, y.tracking_scale);
    number("tune.mu_max", x.mu_max, y.mu_max);
    number("tune.tau_max", x.tau_max, y.tau_max);
    equal("tune.max_failures", x.max_failures, y.max_failures);
    equal("tune.require_lyapunov", x.require_lyapunov, y.require_lyapunov);
    number("tune.nu_design_max", x.nu_design_max, y.nu_design_max);
    equal("tune.objective", x.objective, y.objective);
    equal("tune.pareto", x.pareto, y.pareto);
  }

  std::vector<std::string> differences;

private:
  void fail(const std::string& name, double a, double b) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (%.17g vs %.17g)", a, b);
    differences.push_back(name + buf);
  }
};

/// Writes, re-reads and compares; also checks that writing the re-read study gives the same text.
void expect_round_trip(const StudyConfig& s, const std::string& label) {
  const std::string text = format_study_toml(s, "round trip of " + label);
  StudyConfig back;
  ASSERT_NO_THROW(back = parse_study(text, label + " (written)")) << text;
  FieldComparer cmp;
  cmp.study(s, back);
  for (const auto& d : cmp.differences)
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
  expect_round_trip(StudyConfig{}, "defaults");
}

/// Every field away from its default, with awkward values; optional keys all present.
StudyConfig awkward_study() {
  StudyConfig s;
  s.name = "quote \" backslash \\ tab \t newline \n unicode \xc3\xa9 bell \x07";
  s.description = "";
  s.controller.Lambda = Vec3(0.1 + 0.2, 1.0 / 3.0, 123456789.0);
  s.controller.sigma = Vec3(0.0, 5e-324, 1e300); // zero, the smallest subnormal, a huge value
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
  s.integrator.stepper = "rosenbrock4";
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
  return s;
}

TEST(StudyWriter, AwkwardValuesRoundTrip) {
  expect_round_trip(awkward_study(), "awkward");
}

/// The keys the reader allows in `section` ("" for the root), from its "unknown key" message.
std::set<std::string> allowed_keys(const std::string& section) {
  const std::string text = section.empty() ? "zzz_unknown = 1\n" : "[" + section + "]\nzzz_unknown = 1\n";
  try {
    parse_study(text, "probe.toml");
  } catch (const StudyError& e) {
    const std::string what = e.problem();
    const auto open = what.find("(allowed: ");
    if (open == std::string::npos) return {};
    std::set<std::string> keys;
    std::istringstream list(what.substr(open + 10, what.rfind(')') - open - 10));
    std::string key;
    while (std::getline(list, key, ','))
      keys.insert(key.substr(key.find_first_not_of(' ')));
    return keys;
  }
  return {};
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

TEST(StudyWriter, UnrepresentableStudiesAreRefused) {
  StudyConfig mixed;
  mixed.perturbation.errors.I << 0.1, -0.1, 0.0, 0.0, 0.0;
  EXPECT_THROW(format_study_toml(mixed), std::invalid_argument);
  StudyConfig half;
  half.campaign.target_epsilon = 0.1;
  EXPECT_THROW(format_study_toml(half), std::invalid_argument);
}

TEST(StudyWriter, HeaderIsComments) {
  const std::string text = format_study_toml(StudyConfig{}, "line one\n\nline three");
  EXPECT_EQ(text.rfind("# line one\n#\n# line three\n\n[study]\n", 0), 0u) << text;
}

} // namespace
