#include "io/study_writer.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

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

/// The sign of one [perturbation] group: +1 or -1 when its errors agree (E = 0 under direction
/// -1 is stored as -0.0 and keeps its sign), 0 when they have both signs (a point of a symmetric
/// box): the group is then written signed link by link under direction +1.
int group_sign(const Vec5& errors) {
  // A zero error has no direction (+0 and -0 alike): the sign is that of the nonzero ones.
  int sign = 0;
  for (int i = 0; i < kNumLinks; ++i) {
    if (errors[i] == 0.0) continue;
    const int s = errors[i] < 0.0 ? -1 : 1;
    if (sign != 0 && s != sign) return 0;
    sign = s;
  }
  if (sign == 0) return std::signbit(errors[0]) ? -1 : 1; // all zero: as written (-0 reads back -0)
  return sign;
}

/// Writes the fields a describe() names as `key = value` pairs (base/describe.hpp).  The
/// sections of the root become [tables], deeper sections inline tables { k = v, ... }.
class WriteArchive {
public:
  explicit WriteArchive(std::string path = "", int depth = 0) : path_(std::move(path)), depth_(depth) {}

  void field(const char* key, double x, const Meta& meta) {
    if (x == meta.not_given) return; // tune.mu_max = 0, tune.tau_max = +inf: "not given"
    line(key, format_toml_float(x));
  }
  template <int N> void field(const char* key, const Eigen::Matrix<double, N, 1>& v, const Meta& meta) {
    if ((v.array() == meta.not_given).all()) return; // requirements.peak_tau = 0: "not given"
    line(key, vec(v));
  }
  void field(const char* key, bool b, const Meta& meta) {
    if ((b ? 1.0 : 0.0) == meta.not_given) return; // requirements.contact_kept = false: "not given"
    line(key, b ? "true" : "false");
  }
  void field(const char* key, const std::string& text, const Meta& meta) {
    if (text.empty() && meta.not_given == 0.0) return; // compare.tolerance = "": "not given"
    line(key, format_toml_string(text));
  }
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int>>>
  void field(const char* key, Int n, const Meta&) {
    if constexpr (std::is_unsigned_v<Int> && sizeof(Int) >= sizeof(std::int64_t)) {
      if (n > static_cast<Int>(std::numeric_limits<std::int64_t>::max()))
        throw std::invalid_argument(path_of(key) + ": above the largest TOML integer");
    }
    line(key, std::to_string(n));
  }

  template <class T, std::size_t N>
  void choice(const char* key, const T& value, const Choices<T, N>& table, const Meta&) {
    line(key, format_toml_string(choice_name(table, value)));
  }
  template <std::size_t N>
  void choice(const char* key, const std::string& value, const Names<N>&, const Meta&) {
    line(key, format_toml_string(value));
  }

  void range_pair(const char* key, double lo, double hi, const Meta&) {
    line(key, "[" + format_toml_float(lo) + ", " + format_toml_float(hi) + "]");
  }

  template <std::size_t N>
  void name_list(const char* key, const std::vector<std::string>& names, const Names<N>&, std::size_t,
                 const Meta&) {
    std::string out = "[";
    for (std::size_t i = 0; i < names.size(); ++i)
      out += (i ? ", " : "") + format_toml_string(names[i]);
    line(key, out + "]");
  }

  /// The reader wants both or neither; meta.not_given (0) for both means "not given".
  void both_or_neither(const char* key1, double value1, const char* key2, double value2, const Meta& meta) {
    const bool given1 = value1 != meta.not_given, given2 = value2 != meta.not_given;
    if (given1 != given2)
      throw std::invalid_argument(path_of(key1) + " and " + path_of(key2) + ": both or neither");
    if (!given1) return;
    field(key1, value1, Meta{});
    field(key2, value2, Meta{});
  }

  /// The magnitudes |E| of each group, then the direction of each as an inline table; a group
  /// with errors of both signs as its signed errors under direction +1 (read back bit for bit).
  template <std::size_t G>
  void signed_groups(const char* direction_key, const std::array<SignedGroup, G>& groups, const Meta&) {
    std::string direction = "{ ";
    for (std::size_t k = 0; k < G; ++k) {
      const Vec5& errors = *groups[k].values;
      const int sign = group_sign(errors);
      line(groups[k].key, vec(sign == 0 ? errors : Vec5(errors.cwiseAbs())));
      direction += std::string(k ? ", " : "") + groups[k].key + " = " + std::to_string(sign == 0 ? 1 : sign);
    }
    line(direction_key, direction + " }");
  }

  template <class Fields> void section(const char* key, const char*, Fields&& fields) {
    WriteArchive sub(path_of(key), depth_ + 1);
    fields(sub);
    if (depth_ == 0) {
      if (sub.lines_.empty()) return; // a section that sets nothing ([requirements] by default)
      text_ += (text_.empty() ? "[" : "\n[") + std::string(key) + "]\n";
      for (const auto& [k, v] : sub.lines_)
        text_ += k + " = " + v + "\n";
      return;
    }
    std::string inline_table = "{ ";
    for (std::size_t i = 0; i < sub.lines_.size(); ++i)
      inline_table += (i ? ", " : "") + sub.lines_[i].first + " = " + sub.lines_[i].second;
    line(key, inline_table + " }");
  }

  template <class Check> void check(const char*, Check&&) {} // the reader's business

  const std::string& text() const { return text_; }

private:
  std::string path_of(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  void line(const std::string& key, const std::string& value) { lines_.emplace_back(key, value); }

  std::string path_;
  int depth_;
  std::vector<std::pair<std::string, std::string>> lines_; ///< of this table
  std::string text_;                                       ///< the root: its [sections]
};

} // namespace

std::string format_study_toml(const StudyConfig& s, const std::string& header) {
  std::string out;
  std::istringstream lines(header);
  std::string line;
  while (std::getline(lines, line))
    out += (line.empty() ? "#" : "# " + line) + "\n";
  WriteArchive archive;
  describe(archive, const_cast<StudyConfig&>(s)); // the archive only reads
  if (!out.empty() && !archive.text().empty()) out += "\n";
  return out + archive.text();
}

} // namespace bipedmc
