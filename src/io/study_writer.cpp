#include "io/study_writer.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

namespace bipedmc {

std::string format_toml_float(double x) {
  if (!std::isfinite(x)) throw std::invalid_argument("a study file holds finite numbers only");
  if (x == 0.0) return std::signbit(x) ? "-0.0" : "0.0";
  char buf[40];
  // Shortest %g that reads back the way toml11 reads a float (operator>> of an istringstream).
  // %g switches to an exponent once the decimal exponent reaches the precision ("3e+01" for 30):
  // print such values (below 1e17) with enough digits for positional notation, still exact.
  const auto reads_back = [x](const char* text) {
    std::istringstream in(text);
    double y = 0.0;
    in >> y;
    return y == x;
  };
  int precision = 1;
  for (; precision < 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (reads_back(buf)) break;
  }
  std::snprintf(buf, sizeof buf, "%.*g", precision, x);
  std::string s = buf;
  const int exponent = static_cast<int>(std::floor(std::log10(std::fabs(x))));
  if (s.find('e') != std::string::npos && exponent >= precision && exponent < 17) {
    char positional[40];
    std::snprintf(positional, sizeof positional, "%.*g", exponent + 1, x);
    if (reads_back(positional) && std::string(positional).find('e') == std::string::npos) s = positional;
  }
  // "30" would be a TOML integer: make every number a float (the reader accepts both).
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string format_toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
    case '"': out += "\\\""; break;
    case '\\': out += "\\\\"; break;
    case '\b': out += "\\b"; break;
    case '\t': out += "\\t"; break;
    case '\n': out += "\\n"; break;
    case '\f': out += "\\f"; break;
    case '\r': out += "\\r"; break;
    default:
      if (c < 0x20 || c == 0x7f) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04X", static_cast<unsigned>(c));
        out += buf;
      } else {
        out += ch; // UTF-8 passes through
      }
    }
  }
  return out + "\"";
}

namespace {

template <int N> std::string vec(const Eigen::Matrix<double, N, 1>& v) {
  std::string out = "[";
  for (int i = 0; i < N; ++i)
    out += (i ? ", " : "") + format_toml_float(v[i]);
  return out + "]";
}

std::string boolean(bool b) {
  return b ? "true" : "false";
}

/// Accumulates `key = value` lines.
class Toml {
public:
  void comment_block(const std::string& text) {
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line))
      out_ << (line.empty() ? "#" : "# " + line) << "\n";
  }
  void section(const char* name) { out_ << (out_.tellp() > 0 ? "\n[" : "[") << name << "]\n"; }
  void line(const char* key, const std::string& value) { out_ << key << " = " << value << "\n"; }
  void number(const char* key, double x) { line(key, format_toml_float(x)); }
  template <typename Int> void integer(const char* key, Int n) { line(key, std::to_string(n)); }
  std::string str() const { return out_.str(); }

private:
  std::ostringstream out_;
};

/// +1 or -1 of one [perturbation] group: the sign bit of its errors, which must agree
/// (E = 0 under direction -1 is stored as -0.0 and keeps its sign).
int group_sign(const Vec5& errors, const char* group) {
  const bool negative = std::signbit(errors[0]);
  for (int i = 1; i < kNumLinks; ++i) {
    if (std::signbit(errors[i]) != negative)
      throw std::invalid_argument(std::string("perturbation.") + group +
                                  ": errors of mixed sign cannot be written (one direction per group)");
  }
  return negative ? -1 : 1;
}

std::string quintic(const QuinticBoundary& q) {
  return "{ start = " + format_toml_float(q.start) + ", end = " + format_toml_float(q.end) +
         ", v_start = " + format_toml_float(q.v_start) + ", v_end = " + format_toml_float(q.v_end) +
         ", a_start = " + format_toml_float(q.a_start) + ", a_end = " + format_toml_float(q.a_end) + " }";
}

} // namespace

std::string format_study_toml(const StudyConfig& s, const std::string& header) {
  Toml t;
  if (!header.empty()) t.comment_block(header);

  t.section("study");
  t.line("name", format_toml_string(s.name));
  t.line("description", format_toml_string(s.description));

  t.section("robot");
  t.line("m", vec(s.robot.m));
  t.line("I", vec(s.robot.I));
  t.line("l", vec(s.robot.l));
  t.line("d", vec(s.robot.d));
  t.number("g", s.robot.g);
  t.number("L", s.robot.L);

  t.section("perturbation");
  t.line("mode", format_toml_string(to_string(s.perturbation.mode)));
  const std::pair<const char*, const Vec5*> groups[] = {{"m", &s.perturbation.errors.m},
                                                        {"I", &s.perturbation.errors.I},
                                                        {"l", &s.perturbation.errors.l},
                                                        {"d", &s.perturbation.errors.d}};
  std::string direction = "{ ";
  for (const auto& [key, errors] : groups) {
    t.line(key, vec(Vec5(errors->cwiseAbs())));
    direction += std::string(direction.size() > 2 ? ", " : "") + key + " = " +
                 std::to_string(group_sign(*errors, key));
  }
  t.line("direction", direction + " }");

  const ControllerConfig& c = s.controller;
  t.section("controller");
  t.line("Lambda", vec(c.Lambda));
  t.line("alpha", vec(c.alpha));
  t.line("sigma", vec(c.sigma));
  t.line("eta", vec(c.eta));
  t.line("epsilon", vec(c.epsilon));
  t.number("k_min", c.k_min);
  t.line("switching", format_toml_string(to_string(c.switching)));
  t.line("alpha_from_epsilon", boolean(c.alpha_from_epsilon));
  t.number("alpha_safety", c.alpha_safety);
  t.line("distribution", format_toml_string(to_string(c.distribution)));
  t.number("min_load_share", c.min_load_share);

  t.section("reference");
  t.number("duration", s.reference.duration);
  t.line("x_h", quintic(s.reference.x_h));
  t.line("y_h", quintic(s.reference.y_h));
  t.line("theta_3", quintic(s.reference.theta_3));

  t.section("initial");
  t.line("p_error", vec(s.initial.p_error));
  t.line("p_dot_error", vec(s.initial.p_dot_error));

  const IntegratorConfig& in = s.integrator;
  t.section("integrator");
  t.line("stepper", format_toml_string(in.stepper));
  t.number("abs_tol", in.abs_tol);
  t.number("rel_tol", in.rel_tol);
  t.number("dt_output", in.dt_output);
  t.number("dt_fixed", in.dt_fixed);
  t.integer("max_steps", in.max_steps);

  const UncertaintyConfig& u = s.uncertainty;
  t.section("uncertainty");
  t.line("mode", format_toml_string(to_string(u.mode)));
  t.line("side", format_toml_string(to_string(u.side)));
  t.line("m", vec(u.bound.m));
  t.line("I", vec(u.bound.I));
  t.line("l", vec(u.bound.l));
  t.line("d", vec(u.bound.d));
  t.line("p_error", vec(u.p_error_bound));
  t.line("p_dot_error", vec(u.p_dot_error_bound));

  const CampaignConfig& k = s.campaign;
  t.section("campaign");
  t.integer("samples", k.samples);
  // The reader wants both or neither, each in (0, 1); 0 (the default) means "not given".
  if ((k.target_epsilon != 0.0) != (k.target_delta != 0.0))
    throw std::invalid_argument("campaign.target_epsilon and campaign.target_delta: both or neither");
  if (k.target_epsilon != 0.0) {
    t.number("target_epsilon", k.target_epsilon);
    t.number("target_delta", k.target_delta);
  }
  if (k.seed > static_cast<unsigned long long>(std::numeric_limits<std::int64_t>::max()))
    throw std::invalid_argument("campaign.seed: above the largest TOML integer");
  t.integer("seed", k.seed);
  t.line("design", format_toml_string(to_string(k.design)));
  t.integer("threads", k.threads);
  t.integer("block", k.block);
  t.number("mu_limit", k.mu_limit);
  t.integer("worst_case_starts", k.worst_case_starts);
  t.integer("worst_case_evaluations", k.worst_case_evaluations);

  const DesignConfig& d = s.design;
  t.section("design");
  t.integer("samples", d.samples);
  t.integer("reference_points", d.reference_points);
  t.integer("worst_case_evaluations", d.worst_case_evaluations);
  t.number("eta_margin", d.eta_margin);
  t.number("k_min_margin", d.k_min_margin);
  t.number("nu_target", d.nu_target);
  t.line("keep_sigma", boolean(d.keep_sigma));

  const TuneConfig& g = s.tune;
  t.section("tune");
  t.line("design", format_toml_string(to_string(g.design)));
  t.integer("gain_sets", g.gain_sets);
  t.integer("grid_points", g.grid_points);
  t.line("spacing", format_toml_string(g.log_spacing ? "log" : "linear"));
  t.line("include_base", boolean(g.include_base));
  const std::pair<const char*, const ScaleRange*> scales[] = {{"lambda_scale", &g.lambda_scale},
                                                              {"sigma_scale", &g.sigma_scale},
                                                              {"eta_scale", &g.eta_scale},
                                                              {"epsilon_scale", &g.epsilon_scale},
                                                              {"alpha_scale", &g.alpha_scale}};
  for (const auto& [key, range] : scales)
    t.line(key, "[" + format_toml_float(range->lo) + ", " + format_toml_float(range->hi) + "]");
  if (g.seed > static_cast<unsigned long long>(std::numeric_limits<std::int64_t>::max()))
    throw std::invalid_argument("tune.seed: above the largest TOML integer");
  t.integer("seed", g.seed);
  t.integer("samples", g.samples);
  t.line("tracking_scale", vec(g.tracking_scale));
  // mu_max = 0 (use campaign.mu_limit) and tau_max = +inf (no constraint) are "not given".
  if (g.mu_max != 0.0) t.number("mu_max", g.mu_max);
  if (!std::isinf(g.tau_max)) t.number("tau_max", g.tau_max);
  t.integer("max_failures", g.max_failures);
  t.line("require_lyapunov", boolean(g.require_lyapunov));
  t.number("nu_design_max", g.nu_design_max);
  t.line("objective", format_toml_string(g.objective));
  std::string pareto = "[";
  for (std::size_t i = 0; i < g.pareto.size(); ++i)
    pareto += (i ? ", " : "") + format_toml_string(g.pareto[i]);
  t.line("pareto", pareto + "]");

  return t.str();
}

} // namespace bipedmc
