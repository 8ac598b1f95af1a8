// Field-wise equality of settings: an archive over their descriptions (base/describe.hpp)
// that lists every setting as (dotted key, exact value), doubles by their bits, so that two
// studies compare equal exactly when every described setting is identical (-0.0 != 0.0).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/describe.hpp"

namespace bipedmc {

/// One setting: its dotted key (vector entries "key[i]"), its exact value and a readable form.
struct SettingValue {
  std::string key, exact, shown;
};

/// Lists the settings a describe() names (base/describe.hpp).
class SettingValuesArchive {
public:
  explicit SettingValuesArchive(std::string prefix = "") : prefix_(std::move(prefix)) {}

  void field(const char* key, double x, const Meta&) { number(prefix_ + key, x); }
  template <int N> void field(const char* key, const Eigen::Matrix<double, N, 1>& v, const Meta&) {
    for (int i = 0; i < N; ++i)
      number(prefix_ + key + "[" + std::to_string(i) + "]", v[i]);
  }
  void field(const char* key, bool b, const Meta&) { add(key, b ? "true" : "false"); }
  void field(const char* key, const std::string& s, const Meta&) { add(key, '"' + s + '"'); }
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int>>>
  void field(const char* key, Int n, const Meta&) {
    add(key, std::to_string(n));
  }
  template <class T, std::size_t N>
  void choice(const char* key, const T& value, const Choices<T, N>& table, const Meta&) {
    if constexpr (std::is_enum_v<T>)
      add(key, std::string(choice_name(table, value)) + " (" + std::to_string(static_cast<long long>(value)) +
                   ")");
    else
      add(key, std::string(choice_name(table, value)) + " (" + std::to_string(value) + ")");
  }
  template <std::size_t N>
  void choice(const char* key, const std::string& value, const Names<N>&, const Meta&) {
    add(key, '"' + value + '"');
  }
  void range_pair(const char* key, double lo, double hi, const Meta&) {
    number(prefix_ + key + ".lo", lo);
    number(prefix_ + key + ".hi", hi);
  }
  template <std::size_t N>
  void name_list(const char* key, const std::vector<std::string>& names, const Names<N>&, std::size_t,
                 const Meta&) {
    std::string all;
    for (const std::string& name : names)
      all += (all.empty() ? "\"" : ", \"") + name + '"';
    add(key, "[" + all + "]");
  }
  void both_or_neither(const char* key1, double value1, const char* key2, double value2, const Meta&) {
    number(prefix_ + key1, value1);
    number(prefix_ + key2, value2);
  }
  template <std::size_t G>
  void signed_groups(const char*, const std::array<SignedGroup, G>& groups, const Meta& m) {
    for (const SignedGroup& g : groups)
      field(g.key, *g.values, m);
  }
  template <class Fields> void section(const char* key, const char*, Fields&& fields) {
    SettingValuesArchive sub(prefix_ + key + ".");
    fields(sub);
    for (auto& v : sub.values)
      values.push_back(std::move(v));
  }
  template <class Check> void check(const char*, Check&&) {}

  std::vector<SettingValue> values;

private:
  void add(const std::string& key, const std::string& value) {
    values.push_back({prefix_ + key, value, value});
  }
  void number(const std::string& key, double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    char shown[32];
    std::snprintf(shown, sizeof shown, "%.17g", x);
    values.push_back({key, std::to_string(bits), shown});
  }

  std::string prefix_;
};

/// Every described setting of `s`, in the order of its description.
template <class T> std::vector<SettingValue> setting_values(const T& s) {
  SettingValuesArchive archive;
  describe(archive, const_cast<T&>(s)); // the archive only reads
  return std::move(archive.values);
}

/// The settings where `a` and `b` differ, as "key: a vs b"; empty when every one is identical.
template <class T> std::vector<std::string> setting_differences(const T& a, const T& b) {
  const std::vector<SettingValue> x = setting_values(a), y = setting_values(b);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (x[i].key != y[i].key || x[i].exact != y[i].exact)
      out.push_back(x[i].key + ": " + x[i].shown + " vs " + y[i].shown);
  }
  if (x.size() != y.size()) out.push_back("different numbers of settings");
  return out;
}

} // namespace bipedmc
