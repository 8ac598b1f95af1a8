#include "io/study_schema.hpp"

#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "config/study_config.hpp"
#include "io/study_writer.hpp"

namespace bipedmc {

namespace {

/// A Markdown table cell: '|' escaped.
std::string cell(const std::string& text) {
  std::string out;
  for (const char c : text)
    out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string code(const std::string& text) {
  return "`" + text + "`";
}

template <int N> std::string vec(const Eigen::Matrix<double, N, 1>& v) {
  std::string out = "[";
  for (int i = 0; i < N; ++i)
    out += (i ? ", " : "") + format_toml_float(v[i]);
  return out + "]";
}

/// "`"a"`, `"b"`" of a choice table or a list of names.
template <class Table> std::string one_of(const Table& table) {
  std::string out;
  for (const auto& entry : table) {
    std::string name;
    if constexpr (std::is_same_v<std::decay_t<decltype(entry)>, const char*>)
      name = entry;
    else
      name = entry.first;
    out += (out.empty() ? "" : ", ") + code(format_toml_string(name));
  }
  return out;
}

/// Documents the fields a describe() names, on a default-constructed study: its values are
/// the defaults.
class SchemaArchive {
public:
  explicit SchemaArchive(std::string prefix = "") : prefix_(std::move(prefix)) {}

  void field(const char* key, double x, const Meta& m) {
    row(key, "number", x == m.not_given ? "not given" : code(format_toml_float(x)), m, m.range.condition());
  }
  template <int N> void field(const char* key, const Eigen::Matrix<double, N, 1>& v, const Meta& m) {
    row(key, "vec" + std::to_string(N), code(vec(v)), m, m.range.condition() + " (each)");
  }
  void field(const char* key, bool b, const Meta& m) {
    row(key, "boolean", code(b ? "true" : "false"), m, "");
  }
  void field(const char* key, const std::string& s, const Meta& m) {
    row(key, "string", code(format_toml_string(s)), m, "");
  }
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int>>>
  void field(const char* key, Int n, const Meta& m) {
    row(key, "integer", code(std::to_string(n)), m, m.range.condition());
  }

  template <class T, std::size_t N>
  void choice(const char* key, const T& value, const Choices<T, N>& table, const Meta& m) {
    row(key, "string", code(format_toml_string(choice_name(table, value))), m, "one of " + one_of(table));
  }
  template <std::size_t N>
  void choice(const char* key, const std::string& value, const Names<N>& names, const Meta& m) {
    row(key, "string", code(format_toml_string(value)), m, "one of " + one_of(names));
  }

  void range_pair(const char* key, double lo, double hi, const Meta& m) {
    row(key, "number or [lo, hi]", code("[" + format_toml_float(lo) + ", " + format_toml_float(hi) + "]"), m,
        m.range.condition() + ", lo <= hi");
  }

  template <std::size_t N>
  void name_list(const char* key, const std::vector<std::string>& names, const Names<N>& table,
                 std::size_t min_size, const Meta& m) {
    std::string value = "[";
    for (std::size_t i = 0; i < names.size(); ++i)
      value += (i ? ", " : "") + format_toml_string(names[i]);
    row(key, "array of strings", code(value + "]"), m,
        ">= " + std::to_string(min_size) + " distinct of " + one_of(table));
  }

  void both_or_neither(const char* key1, double value1, const char* key2, double value2, const Meta& m) {
    const std::string together = m.range.condition() + "; with " + code(key2) + " or not at all";
    row(key1, "number", value1 == m.not_given ? "not given" : code(format_toml_float(value1)), m, together);
    row(key2, "number", value2 == m.not_given ? "not given" : code(format_toml_float(value2)), m,
        m.range.condition() + "; with " + code(key1) + " or not at all");
  }

  template <std::size_t G>
  void signed_groups(const char* direction_key, const std::array<SignedGroup, G>& groups, const Meta& m) {
    std::string names;
    for (std::size_t k = 0; k < G; ++k) {
      Meta group = m;
      group.doc = groups[k].doc;
      row(groups[k].key, "vec5", code(vec(Vec5(groups[k].values->cwiseAbs()))), group,
          m.range.condition() + " (each)");
      names += std::string(k ? ", " : "") + groups[k].key;
    }
    rows_.push_back({direction_key, "+1 or -1, or a table {" + names + "} of +1 or -1", code("1"), "",
                     "missing groups: +1",
                     "sign of a group: errors.<group> = direction.<group> * <group> (each link's E may carry "
                     "its own sign)"});
  }

  template <class Fields> void section(const char* key, const char* doc, Fields&& fields) {
    SchemaArchive sub(top_ ? prefix_ + key + "." : "");
    sub.top_ = true;
    fields(sub);
    if (!top_) {
      sections_.push_back({key, doc, std::move(sub.rows_), std::move(sub.checks_)});
      return;
    }
    for (auto& r : sub.rows_)
      rows_.push_back(std::move(r));
    for (auto& c : sub.checks_)
      checks_.push_back(std::move(c));
  }

  template <class Check> void check(const char* doc, Check&&) { checks_.emplace_back(doc); }

  std::string markdown() const {
    std::string out;
    for (const Section& s : sections_) {
      std::string doc = s.doc;
      if (!doc.empty() && doc[0] >= 'a' && doc[0] <= 'z') doc[0] = static_cast<char>(doc[0] - 'a' + 'A');
      out += "### [" + s.key + "]\n\n" + doc + ".\n\n";
      out += "| key | type | default | unit | range | description |\n";
      out += "|---|---|---|---|---|---|\n";
      for (const Row& r : s.rows)
        out += "| " + code(r.key) + " | " + cell(r.type) + " | " + cell(r.value) + " | " + cell(r.unit) +
               " | " + cell(r.range) + " | " + cell(r.doc) + " |\n";
      for (const std::string& c : s.checks)
        out += "\nCheck: " + c + ".\n";
      out += "\n";
    }
    for (const std::string& c : checks_)
      out += "Check across sections: " + c + ".\n\n";
    return out;
  }

private:
  struct Row {
    std::string key, type, value, unit, range, doc;
  };
  struct Section {
    std::string key, doc;
    std::vector<Row> rows;
    std::vector<std::string> checks;
  };

  void row(const std::string& key, const std::string& type, const std::string& value, const Meta& m,
           const std::string& range) {
    rows_.push_back({prefix_ + key, type, value, m.unit, range, m.doc});
  }

  std::string prefix_;
  bool top_ = false; ///< inside a [section] (rows), not the root (sections)
  std::vector<Row> rows_;
  std::vector<std::string> checks_;
  std::vector<Section> sections_;
};

} // namespace

std::string format_study_schema() {
  StudyConfig defaults;
  SchemaArchive archive;
  describe(archive, defaults);
  std::string out =
      "Every section and every key is optional (the default applies); unknown keys are errors.  A "
      "vecN is a number (broadcast to all N entries) or an array of exactly N numbers; integers are "
      "accepted wherever a number is; numbers must be finite.  Units are SI, \"1\" dimensionless.\n\n";
  return out + archive.markdown();
}

} // namespace bipedmc
