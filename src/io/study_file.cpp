// Study file reader.  Schema (every section and key optional; unknown keys are errors):
//
//   [study]        name, description                                   strings
//   [robot]        m, I, l (vec5, > 0), d (vec5, in [0, l_i]), g, L (> 0); then validate()
//   [perturbation] mode = "model_error" | "plant_variation"
//                  m, I, l, d: vec5 magnitudes E in [0, 1)
//                  direction = +1 | -1, or a table {m, I, l, d} of +1 | -1 (missing: +1)
//                  errors.<group> = direction_<group> * E_<group>
//   [controller]   Lambda, alpha, epsilon (vec3, > 0), sigma (vec3, >= 0), eta (vec5, >= 0),
//                  k_min in (0, 2], switching = "tanh" | "sign", alpha_from_epsilon (bool),
//                  alpha_safety > 1, distribution = "pseudo_inverse" | "friction_optimal" |
//                  "min_actuator_torque", min_load_share in (0, 0.5)
//   [reference]    duration > 0; x_h, y_h, theta_3: tables with any of
//                  start, end, v_start, v_end, a_start, a_end
//   [initial]      p_error, p_dot_error (vec3)
//   [integrator]   stepper = "dopri5" | "cash_karp" | "fehlberg78" | "rosenbrock4" | "rk4", abs_tol, rel_tol,
//   dt_fixed (> 0),
//                  dt_output in (0, reference.duration], max_steps (integer > 0)
//   [uncertainty]  mode = "model_error" | "plant_variation", side = "symmetric" | "one_sided"
//                  m, I, l, d: vec5 relative bounds E in [0, 1)
//                  p_error, p_dot_error: vec3 symmetric initial-error bounds, >= 0
//   [campaign]     samples (integer > 0), seed, threads (0: all cores), worst_case_starts,
//                  worst_case_evaluations (integers >= 0), block (integer > 0),
//                  design = "random" | "lhs" | "sobol" | "corners", mu_limit > 0,
//                  target_epsilon, target_delta in (0, 1): both or neither
//   [tune]         design = "grid" | "lhs", gain_sets (integer > 0), grid_points (integer >= 2),
//                  spacing = "linear" | "log", include_base (bool), lambda_scale, sigma_scale,
//                  eta_scale, epsilon_scale, alpha_scale: number or [lo, hi], 0 < lo <= hi;
//                  seed, samples (integer > 0), tracking_scale (vec3, > 0), mu_max, tau_max (> 0),
//                  max_failures (integer >= 0), require_lyapunov (bool), nu_design_max in (0, 1],
//                  objective: an objective
//                  name, pareto: array of >= 2 distinct objective names (src/tune/README.md)
//   [design]       samples (integer > 0), reference_points (integer >= 2),
//                  worst_case_evaluations (integer >= 0), eta_margin >= 1,
//                  k_min_margin in (0, 1], nu_target in (0, 1), keep_sigma (bool)
//
// A vecN is a number (broadcast to all N entries) or an array of exactly N numbers;
// integers are accepted wherever a number is.  Numbers must be finite.
//
// To add a section: write `void read_xxx(TableReader& t, XxxConfig& out)` calling
// t.read(...) once per key, and add `root.section("xxx", read_xxx, cfg.xxx)` to
// read_study().  The keys a reader asks for are the allowed keys of its table.
#include "io/study_file.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include <toml.hpp>

namespace bipedmc {

namespace {

/// Replaces line breaks so that a message stays on one line.
std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

} // namespace

StudyError::StudyError(std::string file, std::string key, std::string what)
    : InputError(one_line(key.empty() ? file + ": " + what : file + ": key '" + key + "': " + what)),
      file_(std::move(file)), key_(std::move(key)), problem_(std::move(what)) {}

namespace {

/// Tables keep their keys sorted, so that error messages do not depend on hashing.
using Value = toml::basic_value<toml::discard_comments, std::map, std::vector>;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Shortest decimal form that reads back as `x` (-3, 0.1, 1e-10).
std::string format_number(double x) {
  char buf[32];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

std::string quoted(const std::string& s) {
  return '"' + s + '"';
}

/// "a, b, c".
std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items)
    out += (out.empty() ? "" : ", ") + item;
  return out;
}

/// The interval a number must lie in.  Each end is open or closed and may be infinite.
struct Interval {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;

  bool contains(double x) const {
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }

  /// "must be > 0", "must be in [0, 1)", ...
  std::string describe() const {
    if (lo == -kInf && hi == kInf) return "must be finite";
    if (hi == kInf) return std::string("must be ") + (lo_open ? "> " : ">= ") + format_number(lo);
    if (lo == -kInf) return std::string("must be ") + (hi_open ? "< " : "<= ") + format_number(hi);
    return std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
           (hi_open ? ")" : "]");
  }
};

constexpr Interval kFinite{};
constexpr Interval kPositive{0.0, kInf, true, false};
constexpr Interval kNonNegative{0.0, kInf, false, false};
constexpr Interval kUnitFraction{0.0, 1.0, false, true}; ///< [0, 1), relative error magnitudes
constexpr Interval kKMin{0.0, 2.0, true, false};         ///< (0, 2]
constexpr Interval kAboveOne{1.0, kInf, true, false};
constexpr Interval kOpenUnit{0.0, 1.0, true, true};   ///< (0, 1), probabilities
constexpr Interval kLoadShare{0.0, 0.5, true, true}; ///< (0, 0.5), share of the normal load per foot

std::string type_name(const Value& v) {
  std::ostringstream out;
  out << v.type();
  return out.str();
}

bool is_number(const Value& v) {
  return v.is_integer() || v.is_floating();
}

/// Prefix of a message about entry i (0-based) of an array of n: "element 2 of 5: ".
std::string element_label(int i, int n) {
  return "element " + std::to_string(i + 1) + " of " + std::to_string(n) + ": ";
}

/// One TOML table being read, with its dotted path for messages.  Every key the reader
/// is asked for is recorded, and finish() rejects the table's other keys: the list of
/// allowed keys is the list of reads and cannot drift from it.
class TableReader {
public:
  TableReader(const Value& table, std::string path, const std::string& file)
      : table_(table), path_(std::move(path)), file_(file) {}

  /// Dotted path of `key` in this table; the table's own path for an empty key.
  std::string path_of(const std::string& key) const {
    if (key.empty()) return path_;
    return path_.empty() ? key : path_ + "." + key;
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw StudyError(file_, path_of(key), problem);
  }

  /// The value of `key`, or nullptr when the table does not have it.
  const Value* find(const std::string& key) {
    if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
    const auto& entries = table_.as_table();
    const auto it = entries.find(key);
    return it == entries.end() ? nullptr : &it->second;
  }

  bool has(const std::string& key) { return find(key) != nullptr; }

  bool has_table(const std::string& key) {
    const Value* v = find(key);
    return v != nullptr && v->is_table();
  }

  /// Rejects the first key of the table that no read asked for.
  void finish() const {
    for (const auto& [key, value] : table_.as_table()) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      fail(key, std::string(value.is_table() ? "unknown section" : "unknown key") +
                    " (allowed: " + join(known_) + ")");
    }
  }

  /// When the table has `key`, reads that sub-table with read_fields(reader, out) and
  /// rejects its unknown keys.
  template <typename ReadFields, typename T>
  void section(const std::string& key, ReadFields read_fields, T& out) {
    const Value* v = find(key);
    if (v == nullptr) return;
    if (!v->is_table()) fail(key, "expected a table, got " + type_name(*v));
    TableReader sub(*v, path_of(key), file_);
    read_fields(sub, out);
    sub.finish();
  }

  void read(const std::string& key, double& out, const Interval& range = kFinite) {
    if (const Value* v = find(key)) out = number(key, *v, range, "");
  }

  /// An integer (a float is refused) in `range` that `Int` can hold.
  template <typename Int, typename = std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>>>
  void read(const std::string& key, Int& out, const Interval& range) {
    const Value* v = find(key);
    if (v == nullptr) return;
    const std::int64_t n = typed(key, *v, toml::value_t::integer, "an integer").as_integer();
    if (!range.contains(static_cast<double>(n))) fail(key, range.describe() + ", got " + std::to_string(n));
    using Limits = std::numeric_limits<Int>;
    bool fits;
    if constexpr (std::is_signed_v<Int>)
      fits = n >= static_cast<std::int64_t>(Limits::min()) && n <= static_cast<std::int64_t>(Limits::max());
    else
      fits = n >= 0 && static_cast<std::uint64_t>(n) <= static_cast<std::uint64_t>(Limits::max());
    if (!fits)
      fail(key, "must be in [" + std::to_string(Limits::min()) + ", " + std::to_string(Limits::max()) +
                    "], got " + std::to_string(n));
    out = static_cast<Int>(n);
  }

  void read(const std::string& key, bool& out) {
    if (const Value* v = find(key)) out = typed(key, *v, toml::value_t::boolean, "a boolean").as_boolean();
  }

  void read(const std::string& key, std::string& out) {
    if (const Value* v = find(key))
      out = toml::get<std::string>(typed(key, *v, toml::value_t::string, "a string"));
  }

  /// A number (broadcast) or an array of exactly N numbers, each in `range`.
  template <int N>
  void read(const std::string& key, Eigen::Matrix<double, N, 1>& out, const Interval& range = kFinite) {
    const Value* v = find(key);
    if (v == nullptr) return;
    if (is_number(*v)) {
      out.setConstant(number(key, *v, range, ""));
      return;
    }
    const std::string expected = "expected a number or an array of " + std::to_string(N) + " numbers, got ";
    if (!v->is_array()) fail(key, expected + type_name(*v));
    const auto& items = v->as_array();
    if (items.size() != static_cast<std::size_t>(N))
      fail(key, expected + "an array of " + std::to_string(items.size()));
    for (int i = 0; i < N; ++i)
      out[i] = number(key, items[static_cast<std::size_t>(i)], range, element_label(i, N));
  }

  /// A string naming one of `choices`; stores the matching value.
  template <typename T>
  void read_choice(const std::string& key, std::initializer_list<std::pair<const char*, T>> choices, T& out) {
    const Value* v = find(key);
    if (v == nullptr) return;
    const auto name = toml::get<std::string>(typed(key, *v, toml::value_t::string, "a string"));
    std::vector<std::string> names;
    for (const auto& [choice_name, choice] : choices) {
      if (name == choice_name) {
        out = choice;
        return;
      }
      names.push_back(quoted(choice_name));
    }
    fail(key, "must be one of " + join(names) + ", got " + quoted(name));
  }

  /// The integer +1 or -1.
  void read_sign(const std::string& key, double& out) {
    const Value* v = find(key);
    if (v == nullptr) return;
    const auto n = typed(key, *v, toml::value_t::integer, "the integer +1 or -1").as_integer();
    if (n != 1 && n != -1) fail(key, "must be +1 or -1, got " + std::to_string(n));
    out = static_cast<double>(n);
  }

private:
  const Value& typed(const std::string& key, const Value& v, toml::value_t type, const char* expected) const {
    if (v.type() != type) fail(key, std::string("expected ") + expected + ", got " + type_name(v));
    return v;
  }

  /// `v` as a number in `range`; `element` prefixes the message for array entries.
  double number(const std::string& key, const Value& v, const Interval& range,
                const std::string& element) const {
    if (!is_number(v)) fail(key, element + "expected a number, got " + type_name(v));
    const double x = v.is_integer() ? static_cast<double>(v.as_integer()) : v.as_floating();
    if (!range.contains(x)) fail(key, element + range.describe() + ", got " + format_number(x));
    return x;
  }

  const Value& table_;
  std::string path_;
  const std::string& file_;
  std::vector<std::string> known_; ///< keys asked for, in order: the allowed keys
};

// --- Sections ----------------------------------------------------------------------------

/// The parameter groups of the robot and of the uncertainty model, by study-file key.
struct ParamGroupKey {
  const char* key;
  Vec5 BipedParams::*param;
  Vec5 RelativeErrors::*error;
  Interval robot_range;
};
const std::array<ParamGroupKey, 4> kParamGroups = {{
    {"m", &BipedParams::m, &RelativeErrors::m, kPositive},
    {"I", &BipedParams::I, &RelativeErrors::I, kPositive},
    {"l", &BipedParams::l, &RelativeErrors::l, kPositive},
    {"d", &BipedParams::d, &RelativeErrors::d, kNonNegative},
}};
using GroupSigns = std::array<double, kParamGroups.size()>;

void read_header(TableReader& t, StudyConfig& cfg) {
  t.read("name", cfg.name);
  t.read("description", cfg.description);
}

void read_robot(TableReader& t, BipedParams& robot) {
  for (const auto& group : kParamGroups)
    t.read(group.key, robot.*group.param, group.robot_range);
  t.read("g", robot.g, kPositive);
  t.read("L", robot.L, kPositive);
  for (int i = 0; i < kNumLinks; ++i) {
    if (robot.d[i] > robot.l[i])
      t.fail("d", element_label(i, kNumLinks) + "must be <= l = " + format_number(robot.l[i]) + ", got " +
                      format_number(robot.d[i]));
  }
  const std::string problem = validate(robot);
  if (!problem.empty()) t.fail("", problem);
}

void read_group_signs(TableReader& t, GroupSigns& signs) {
  for (std::size_t k = 0; k < kParamGroups.size(); ++k)
    t.read_sign(kParamGroups[k].key, signs[k]);
}

void read_perturbation(TableReader& t, PerturbationConfig& p) {
  t.read_choice(
      "mode",
      {{"model_error", UncertaintyMode::kModelError}, {"plant_variation", UncertaintyMode::kPlantVariation}},
      p.mode);
  GroupSigns signs;
  signs.fill(1.0);
  if (t.has_table("direction")) {
    t.section("direction", read_group_signs, signs);
  } else {
    double sign = 1.0;
    t.read_sign("direction", sign);
    signs.fill(sign);
  }
  for (std::size_t k = 0; k < kParamGroups.size(); ++k) {
    Vec5& error = p.errors.*kParamGroups[k].error;
    t.read(kParamGroups[k].key, error, kUnitFraction);
    error *= signs[k];
  }
}

void read_controller(TableReader& t, ControllerConfig& c) {
  t.read("Lambda", c.Lambda, kPositive);
  t.read("alpha", c.alpha, kPositive);
  t.read("sigma", c.sigma, kNonNegative);
  t.read("eta", c.eta, kNonNegative);
  t.read("epsilon", c.epsilon, kPositive);
  t.read("k_min", c.k_min, kKMin);
  t.read_choice("switching", {{"tanh", Switching::kTanh}, {"sign", Switching::kSign}}, c.switching);
  t.read("alpha_from_epsilon", c.alpha_from_epsilon);
  t.read("alpha_safety", c.alpha_safety, kAboveOne);
  t.read_choice("distribution",
                {{"pseudo_inverse", TorqueDistribution::kPseudoInverse},
                 {"friction_optimal", TorqueDistribution::kFrictionOptimal},
                 {"min_actuator_torque", TorqueDistribution::kMinActuatorTorque}},
                c.distribution);
  t.read("min_load_share", c.min_load_share, kLoadShare);
}

void read_quintic(TableReader& t, QuinticBoundary& q) {
  const std::pair<const char*, double QuinticBoundary::*> fields[] = {
      {"start", &QuinticBoundary::start},     {"end", &QuinticBoundary::end},
      {"v_start", &QuinticBoundary::v_start}, {"v_end", &QuinticBoundary::v_end},
      {"a_start", &QuinticBoundary::a_start}, {"a_end", &QuinticBoundary::a_end},
  };
  for (const auto& [key, field] : fields)
    t.read(key, q.*field);
}

void read_reference(TableReader& t, ReferenceConfig& r) {
  t.read("duration", r.duration, kPositive);
  const std::pair<const char*, QuinticBoundary ReferenceConfig::*> coords[] = {
      {"x_h", &ReferenceConfig::x_h}, {"y_h", &ReferenceConfig::y_h}, {"theta_3", &ReferenceConfig::theta_3}};
  for (const auto& [key, coord] : coords)
    t.section(key, read_quintic, r.*coord);
}

void read_initial(TableReader& t, InitialStateConfig& s) {
  t.read("p_error", s.p_error);
  t.read("p_dot_error", s.p_dot_error);
}

void read_integrator(TableReader& t, IntegratorConfig& c) {
  t.read_choice<std::string>("stepper",
                             {{"dopri5", "dopri5"},
                              {"cash_karp", "cash_karp"},
                              {"fehlberg78", "fehlberg78"},
                              {"rosenbrock4", "rosenbrock4"},
                              {"rk4", "rk4"}},
                             c.stepper);
  t.read("abs_tol", c.abs_tol, kPositive);
  t.read("rel_tol", c.rel_tol, kPositive);
  t.read("dt_output", c.dt_output, kPositive);
  t.read("dt_fixed", c.dt_fixed, kPositive);
  t.read("max_steps", c.max_steps, kPositive);
}

void read_uncertainty(TableReader& t, UncertaintyConfig& u) {
  t.read_choice(
      "mode",
      {{"model_error", UncertaintyMode::kModelError}, {"plant_variation", UncertaintyMode::kPlantVariation}},
      u.mode);
  t.read_choice("side", {{"symmetric", BoundSide::kSymmetric}, {"one_sided", BoundSide::kOneSided}}, u.side);
  for (const auto& group : kParamGroups)
    t.read(group.key, u.bound.*group.error, kUnitFraction);
  t.read("p_error", u.p_error_bound, kNonNegative);
  t.read("p_dot_error", u.p_dot_error_bound, kNonNegative);
}

void read_campaign(TableReader& t, CampaignConfig& c) {
  t.read("samples", c.samples, kPositive);
  const bool has_epsilon = t.has("target_epsilon");
  const bool has_delta = t.has("target_delta");
  t.read("target_epsilon", c.target_epsilon, kOpenUnit);
  t.read("target_delta", c.target_delta, kOpenUnit);
  if (has_epsilon != has_delta) {
    const char* missing = has_epsilon ? "target_delta" : "target_epsilon";
    const char* given = has_epsilon ? "target_epsilon" : "target_delta";
    t.fail(missing, "missing: must be given together with " + t.path_of(given));
  }
  t.read("seed", c.seed, kNonNegative);
  t.read_choice("design",
                {{"random", SamplingDesign::kRandom},
                 {"lhs", SamplingDesign::kLatinHypercube},
                 {"sobol", SamplingDesign::kSobol},
                 {"corners", SamplingDesign::kCorners}},
                c.design);
  t.read("threads", c.threads, kNonNegative);
  t.read("block", c.block, kPositive);
  t.read("mu_limit", c.mu_limit, kPositive);
  t.read("worst_case_starts", c.worst_case_starts, kNonNegative);
  t.read("worst_case_evaluations", c.worst_case_evaluations, kNonNegative);
}

void read_design(TableReader& t, DesignConfig& d) {
  t.read("samples", d.samples, kPositive);
  t.read("reference_points", d.reference_points, Interval{2.0, kInf, false, false});
  t.read("worst_case_evaluations", d.worst_case_evaluations, kNonNegative);
  t.read("eta_margin", d.eta_margin, Interval{1.0, kInf, false, false});
  t.read("k_min_margin", d.k_min_margin, Interval{0.0, 1.0, true, false});
  t.read("nu_target", d.nu_target, kOpenUnit);
  t.read("keep_sigma", d.keep_sigma);
}

/// A scale-factor range of [tune]: a number (fixed factor) or [lo, hi] with 0 < lo <= hi.
void read_scale_range(TableReader& t, const std::string& key, ScaleRange& out) {
  if (!t.has(key)) return;
  Vec2 range(out.lo, out.hi);
  t.read(key, range, kPositive);
  if (range[0] > range[1])
    t.fail(key, "must be [lo, hi] with lo <= hi, got [" + format_number(range[0]) + ", " +
                    format_number(range[1]) + "]");
  out.lo = range[0];
  out.hi = range[1];
}

/// Names of the objectives of `bipedmc tune` (src/tune/tune_objectives.hpp, kTuneObjectiveNames).
const char* const kTuneObjectiveKeys[] = {"e_worst",    "e_q99",    "mu_worst",        "tau_peak",
                                          "chattering", "nu_worst", "nu_design_worst", "lyapunov_violations",
                                          "failures"};

void read_tune(TableReader& t, TuneConfig& c) {
  t.read_choice("design", {{"grid", GainDesign::kGrid}, {"lhs", GainDesign::kLatinHypercube}}, c.design);
  t.read("gain_sets", c.gain_sets, kPositive);
  t.read("grid_points", c.grid_points, Interval{2.0, kInf, false, false});
  t.read_choice("spacing", {{"linear", false}, {"log", true}}, c.log_spacing);
  t.read("include_base", c.include_base);
  read_scale_range(t, "lambda_scale", c.lambda_scale);
  read_scale_range(t, "sigma_scale", c.sigma_scale);
  read_scale_range(t, "eta_scale", c.eta_scale);
  read_scale_range(t, "epsilon_scale", c.epsilon_scale);
  read_scale_range(t, "alpha_scale", c.alpha_scale);
  t.read("seed", c.seed, kNonNegative);
  t.read("samples", c.samples, kPositive);
  t.read("tracking_scale", c.tracking_scale, kPositive);
  t.read("mu_max", c.mu_max, kPositive);
  t.read("tau_max", c.tau_max, kPositive);
  t.read("max_failures", c.max_failures, kNonNegative);
  t.read("require_lyapunov", c.require_lyapunov);
  t.read("nu_design_max", c.nu_design_max, Interval{0.0, 1.0, true, false});
  std::vector<std::pair<const char*, std::string>> names;
  for (const char* name : kTuneObjectiveKeys)
    names.emplace_back(name, name);
  const auto choose = [&](const std::string& key, const Value& v, const std::string& element) {
    if (!v.is_string()) t.fail(key, element + "expected a string, got " + type_name(v));
    const auto name = toml::get<std::string>(v);
    std::vector<std::string> allowed;
    for (const auto& [choice, value] : names) {
      if (name == choice) return value;
      allowed.push_back(quoted(choice));
    }
    t.fail(key, element + "must be one of " + join(allowed) + ", got " + quoted(name));
  };
  if (const Value* v = t.find("objective")) c.objective = choose("objective", *v, "");
  if (const Value* v = t.find("pareto")) {
    if (!v->is_array()) t.fail("pareto", "expected an array of objective names, got " + type_name(*v));
    const auto& items = v->as_array();
    if (items.size() < 2)
      t.fail("pareto", "needs at least 2 objectives, got " + std::to_string(items.size()));
    c.pareto.clear();
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string name =
          choose("pareto", items[i], element_label(static_cast<int>(i), static_cast<int>(items.size())));
      if (std::find(c.pareto.begin(), c.pareto.end(), name) != c.pareto.end())
        t.fail("pareto", "objective " + quoted(name) + " is listed twice");
      c.pareto.push_back(name);
    }
  }
}

/// Checks between sections, once all of them are read.
void check_consistency(const TableReader& root, const StudyConfig& cfg) {
  if (cfg.integrator.dt_output > cfg.reference.duration)
    root.fail("integrator.dt_output",
              "must be <= reference.duration = " + format_number(cfg.reference.duration) + ", got " +
                  format_number(cfg.integrator.dt_output));
}

StudyConfig read_study(const Value& document, const std::string& file) {
  StudyConfig cfg;
  TableReader root(document, "", file);
  root.section("study", read_header, cfg);
  root.section("robot", read_robot, cfg.robot);
  root.section("perturbation", read_perturbation, cfg.perturbation);
  root.section("controller", read_controller, cfg.controller);
  root.section("reference", read_reference, cfg.reference);
  root.section("initial", read_initial, cfg.initial);
  root.section("integrator", read_integrator, cfg.integrator);
  root.section("uncertainty", read_uncertainty, cfg.uncertainty);
  root.section("campaign", read_campaign, cfg.campaign);
  root.section("tune", read_tune, cfg.tune);
  root.section("design", read_design, cfg.design);
  root.finish();
  check_consistency(root, cfg);
  return cfg;
}

// --- TOML syntax errors ------------------------------------------------------------------

/// toml11's multi-line report, e.g.
///   [error] toml::parse_key_value_pair: missing value after key-value separator '='
///    --> f.toml
///      |
///    1 | a =
///      |    ^--- expected value, but got nothing
/// condensed to one line: "missing value after key-value separator '=' (line 1, column 4:
/// expected value, but got nothing)".  Several marked places are joined with "; ".
std::string condense_toml_report(const std::string& report) {
  static const std::regex kHeader(R"(^\[error\] (toml::\w+: )?)");
  static const std::regex kCodeLine(R"(^\s*(\d+) \|)");
  static const std::regex kMarkerLine(R"(^\s*\| ( *)[\^~]+-*\s*(.*)$)");
  std::istringstream lines(report);
  std::string line, message, line_number = "?";
  std::vector<std::string> places;
  std::getline(lines, message);
  message = std::regex_replace(message, kHeader, "");
  std::smatch match;
  while (std::getline(lines, line)) {
    if (std::regex_search(line, match, kCodeLine)) {
      line_number = match[1];
    } else if (std::regex_match(line, match, kMarkerLine)) {
      std::string place = "line " + line_number + ", column " + std::to_string(match[1].length() + 1);
      if (match[2].length() > 0) place += ": " + match[2].str();
      places.push_back(place);
    }
  }
  std::string condensed = message;
  for (std::size_t i = 0; i < places.size(); ++i)
    condensed += (i == 0 ? " (" : "; ") + places[i];
  return places.empty() ? condensed : condensed + ")";
}

Value parse_toml(const std::string& text, const std::string& file) {
  std::istringstream in(text);
  try {
    return toml::parse<toml::discard_comments, std::map, std::vector>(in, file);
  } catch (const std::exception& e) {
    throw StudyError(file, "", "invalid TOML: " + condense_toml_report(e.what()));
  }
}

} // namespace

StudyConfig parse_study(const std::string& text, const std::string& file_name) {
  StudyConfig cfg = read_study(parse_toml(text, file_name), file_name);
  cfg.source_text = text;
  return cfg;
}

StudyConfig load_study(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw StudyError(path, "", "cannot read file: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StudyError(path, "", std::string("cannot open file: ") + std::strerror(errno));
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw StudyError(path, "", "cannot read file");
  StudyConfig cfg = parse_study(text, path);
  cfg.source_path = path;
  return cfg;
}

} // namespace bipedmc
