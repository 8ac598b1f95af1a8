// Study file reader: a TOML archive over the one description of every setting
// (base/describe.hpp; the schema is `bipedmc schema`, README "Study files").  Every section
// and key is optional, unknown keys are errors, and every value is validated:
//
//   A vecN is a number (broadcast to all N entries) or an array of exactly N numbers;
//   integers are accepted wherever a number is.  Numbers must be finite.
//
// The keys the description names are the allowed keys of each table, in its order.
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
#include <functional>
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

constexpr Interval kFinite = range::kFinite;

std::string type_name(const Value& v) {
  std::ostringstream out;
  out << v.type();
  return out.str();
}

/// toml11 saturates an integer literal beyond the 64 bits of a TOML integer to the nearest
/// limit (99999999999999999999 reads as 2^63 - 1).  A value at a limit is therefore checked
/// against its literal in the file: it is an overflow unless the literal is that limit.
bool integer_literal_overflows(const Value& v, std::int64_t n) {
  if (n != std::numeric_limits<std::int64_t>::max() && n != std::numeric_limits<std::int64_t>::min())
    return false;
  const toml::source_location loc = v.location();
  if (loc.column() < 1 || loc.line_str().size() < loc.column() - 1 + loc.region()) return true;
  std::string literal;
  for (char c : loc.line_str().substr(loc.column() - 1, loc.region()))
    if (c != '_' && c != '+') literal += c;
  return literal != std::to_string(n); // hex, octal, binary forms of the limits count as overflow too
}

bool is_number(const Value& v) {
  return v.is_integer() || v.is_floating();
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

  /// Rejects the first key of the table that no read asked for, naming the closest allowed key
  /// when one is near (a typo: at most 2 edits, or a third of the key's length).
  void finish() const {
    for (const auto& [key, value] : table_.as_table()) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string hint;
      std::size_t best = std::max<std::size_t>(2, key.size() / 3) + 1;
      for (const std::string& k : known_) {
        const std::size_t d = edit_distance(key, k);
        if (d < best) best = d, hint = "did you mean " + k + "? ";
      }
      fail(key, std::string(value.is_table() ? "unknown section" : "unknown key") + " (" + hint +
                    "allowed: " + join(known_) + ")");
    }
  }

  /// Levenshtein distance: the fewest insertions, deletions and substitutions from a to b.
  static std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
      row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diagonal = up;
      }
    }
    return row[b.size()];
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
    if (integer_literal_overflows(*v, n))
      fail(key, "does not fit a 64-bit integer (TOML integers are in [-2^63, 2^63 - 1])");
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

// --- The reading archive ------------------------------------------------------------------

/// Reads the fields a describe() names from one table (base/describe.hpp).  Checks of a
/// table run once its fields are read and its unknown keys rejected; checks of the root after
/// the whole file is read.
class ReadArchive {
public:
  explicit ReadArchive(TableReader& table) : t_(table) {}

  template <class T> void field(const char* key, T& value, const Meta& meta) {
    if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::string>)
      t_.read(key, value);
    else
      t_.read(key, value, meta.range);
  }

  template <class T, std::size_t N>
  void choice(const char* key, T& value, const Choices<T, N>& table, const Meta&) {
    const Value* v = t_.find(key);
    if (v == nullptr) return;
    const std::string name = string_of(key, *v, "");
    for (const auto& [choice_name, choice] : table) {
      if (name == choice_name) {
        value = choice;
        return;
      }
    }
    fail_choice(key, table, name, "");
  }

  template <std::size_t N>
  void choice(const char* key, std::string& value, const Names<N>& names, const Meta&) {
    if (const Value* v = t_.find(key)) value = named(key, *v, names, "");
  }

  void range_pair(const char* key, double& lo, double& hi, const Meta& meta) {
    if (!t_.has(key)) return;
    Vec2 range(lo, hi);
    t_.read(key, range, meta.range);
    if (range[0] > range[1])
      t_.fail(key, "must be [lo, hi] with lo <= hi, got [" + format_number(range[0]) + ", " +
                       format_number(range[1]) + "]");
    lo = range[0];
    hi = range[1];
  }

  template <std::size_t N>
  void name_list(const char* key, std::vector<std::string>& out, const Names<N>& names, std::size_t min_size,
                 const Meta&) {
    const Value* v = t_.find(key);
    if (v == nullptr) return;
    if (!v->is_array()) t_.fail(key, "expected an array of names, got " + type_name(*v));
    const auto& items = v->as_array();
    if (items.size() < min_size)
      t_.fail(key,
              "needs at least " + std::to_string(min_size) + " names, got " + std::to_string(items.size()));
    out.clear();
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string name =
          named(key, items[i], names, element_label(static_cast<int>(i), static_cast<int>(items.size())));
      if (std::find(out.begin(), out.end(), name) != out.end())
        t_.fail(key, quoted(name) + " is listed twice");
      out.push_back(name);
    }
  }

  void both_or_neither(const char* key1, double& value1, const char* key2, double& value2, const Meta& meta) {
    const bool has1 = t_.has(key1);
    const bool has2 = t_.has(key2);
    t_.read(key1, value1, meta.range);
    t_.read(key2, value2, meta.range);
    if (has1 != has2)
      t_.fail(has1 ? key2 : key1, "missing: must be given together with " + t_.path_of(has1 ? key1 : key2));
  }

  template <std::size_t G>
  void signed_groups(const char* direction_key, const std::array<SignedGroup, G>& groups, const Meta& meta) {
    std::array<double, G> signs;
    signs.fill(1.0);
    if (t_.has_table(direction_key)) {
      t_.section(
          direction_key,
          [&](TableReader& sub, std::array<double, G>& out) {
            for (std::size_t k = 0; k < G; ++k)
              sub.read_sign(groups[k].key, out[k]);
          },
          signs);
    } else {
      double sign = 1.0;
      t_.read_sign(direction_key, sign);
      signs.fill(sign);
    }
    for (std::size_t k = 0; k < G; ++k) {
      t_.read(groups[k].key, *groups[k].values, meta.range);
      *groups[k].values *= signs[k];
    }
  }

  /// A sub-table: its fields, then its unknown keys, then its checks, so that a misspelt key is
  /// reported as itself and never as the check of another key that it was meant to satisfy.
  template <class Fields> void section(const char* key, const char*, Fields&& fields) {
    int unused = 0;
    t_.section(
        key,
        [&](TableReader& sub, int&) {
          ReadArchive archive(sub);
          fields(archive);
          archive.finish();
        },
        unused);
  }

  /// A check of the table, run by finish() once every field is read and no key is unknown.
  template <class Check> void check(const char*, Check&& problem) {
    deferred_.emplace_back(std::forward<Check>(problem));
  }

  /// Rejects the unknown keys of the table, then runs its checks.
  void finish() {
    t_.finish();
    for (const auto& problem : deferred_)
      run(problem());
  }

private:
  void run(const Problem& p) const {
    if (!p.message.empty()) t_.fail(p.key, p.message);
  }

  std::string string_of(const std::string& key, const Value& v, const std::string& element) const {
    if (!v.is_string()) t_.fail(key, element + "expected a string, got " + type_name(v));
    return toml::get<std::string>(v);
  }

  template <class Table>
  [[noreturn]] void fail_choice(const std::string& key, const Table& table, const std::string& name,
                                const std::string& element) const {
    std::vector<std::string> allowed;
    for (const auto& entry : table) {
      if constexpr (std::is_same_v<std::decay_t<decltype(entry)>, const char*>)
        allowed.push_back(quoted(entry));
      else
        allowed.push_back(quoted(entry.first));
    }
    t_.fail(key, element + "must be one of " + join(allowed) + ", got " + quoted(name));
  }

  template <std::size_t N>
  std::string named(const std::string& key, const Value& v, const Names<N>& names,
                    const std::string& element) const {
    const std::string name = string_of(key, v, element);
    for (const char* allowed : names) {
      if (name == allowed) return name;
    }
    fail_choice(key, names, name, element);
  }

  TableReader& t_;
  std::vector<std::function<Problem()>> deferred_;
};

StudyConfig read_study(const Value& document, const std::string& file) {
  StudyConfig cfg;
  TableReader root(document, "", file);
  ReadArchive archive(root);
  describe(archive, cfg);
  archive.finish();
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
