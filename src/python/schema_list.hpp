// The settings of a study file as a flat list, for the Python module: an archive over the
// settings' descriptions (base/describe.hpp), like the Markdown schema of `bipedmc schema`
// (io/study_schema.cpp).  Python builds the properties of `bipedmc.Study` (and their
// docstrings with unit and range) from this list, so no key is named twice.
#pragma once

#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc::python {

/// One key of a study file.
struct SettingInfo {
  std::string section; ///< top-level section ("controller")
  std::string key;     ///< key within the section ("Lambda"); dotted for a sub-table
  std::string type;    ///< "number", "integer", "boolean", "string", "vec3", "vec5", "choice", ...
  std::string unit;    ///< SI unit, "1" dimensionless, "" for non-numbers
  std::string doc;     ///< one line
  std::string range;   ///< "> 0", "one of ...", "" when any value of the type is allowed
};

struct SectionInfo {
  std::string key, doc;
};

/// Collects the keys a describe() names (values are not looked at: the TOML writer gives them).
class SettingListArchive {
public:
  std::vector<SettingInfo> settings;
  std::vector<SectionInfo> sections;

  void field(const char* key, double, const Meta& m) { add(key, "number", m, m.range.condition()); }
  template <int N> void field(const char* key, const Eigen::Matrix<double, N, 1>&, const Meta& m) {
    add(key, "vec" + std::to_string(N), m, m.range.condition() + " (each)");
  }
  void field(const char* key, bool, const Meta& m) { add(key, "boolean", m, ""); }
  void field(const char* key, const std::string&, const Meta& m) { add(key, "string", m, ""); }
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int>>>
  void field(const char* key, Int, const Meta& m) {
    add(key, "integer", m, m.range.condition());
  }
  template <class T, std::size_t N>
  void choice(const char* key, const T&, const Choices<T, N>& table, const Meta& m) {
    std::string names;
    for (const auto& entry : table)
      names += (names.empty() ? "" : ", ") + std::string("'") + entry.first + "'";
    add(key, "string", m, "one of " + names);
  }
  template <std::size_t N>
  void choice(const char* key, const std::string&, const Names<N>& table, const Meta& m) {
    std::string names;
    for (const char* name : table)
      names += (names.empty() ? "" : ", ") + std::string("'") + name + "'";
    add(key, "string", m, "one of " + names);
  }
  void range_pair(const char* key, double, double, const Meta& m) {
    add(key, "number or [lo, hi]", m, m.range.condition() + ", lo <= hi");
  }
  template <std::size_t N>
  void name_list(const char* key, const std::vector<std::string>&, const Names<N>& table,
                 std::size_t min_size, const Meta& m) {
    std::string names;
    for (const char* name : table)
      names += (names.empty() ? "" : ", ") + std::string("'") + name + "'";
    add(key, "array of strings", m, ">= " + std::to_string(min_size) + " distinct of " + names);
  }
  void both_or_neither(const char* key1, double, const char* key2, double, const Meta& m) {
    add(key1, "number", m, m.range.condition() + "; with " + key2 + " or not at all");
    add(key2, "number", m, m.range.condition() + "; with " + key1 + " or not at all");
  }
  template <std::size_t G>
  void signed_groups(const char* direction_key, const std::array<SignedGroup, G>& groups, const Meta& m) {
    std::string names;
    for (std::size_t k = 0; k < G; ++k) {
      Meta group = m;
      group.doc = groups[k].doc;
      add(groups[k].key, "vec5", group, m.range.condition() + " (each)");
      names += std::string(k ? ", " : "") + groups[k].key;
    }
    Meta direction;
    direction.doc = "sign of a group: errors.<group> = direction.<group> * <group> (each link's E may carry "
                    "its own sign)";
    add(direction_key, "+1 or -1, or a table {" + names + "} of +1 or -1", direction, "missing groups: +1");
  }
  template <class Fields> void section(const char* key, const char* doc, Fields&& fields) {
    if (depth_ == 0) {
      sections.push_back({key, doc});
      section_ = key;
      prefix_.clear();
    } else {
      prefix_ += std::string(key) + ".";
    }
    ++depth_;
    fields(*this);
    --depth_;
    if (depth_ > 0) prefix_.erase(prefix_.size() - std::string(key).size() - 1);
  }
  template <class Check> void check(const char*, Check&&) {}

private:
  void add(const std::string& key, const std::string& type, const Meta& m, const std::string& range) {
    settings.push_back({section_, prefix_ + key, type, m.unit, m.doc, range});
  }
  int depth_ = 0;
  std::string section_, prefix_;
};

} // namespace bipedmc::python
