// The scalar settings of a config struct as HDF5 attributes of a group: an archive over their
// descriptions (base/describe.hpp).  Numbers are float64, integers int64, booleans the int64
// 0/1, choices and strings UTF-8 strings (their study-file names).  Vectors and sub-tables are
// left to the caller, who writes them as datasets with their units and column names
// (io/simulation_writer.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "base/describe.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {

class H5AttributeArchive {
public:
  explicit H5AttributeArchive(H5Group& group) : g_(group) {}

  void field(const char* key, double x, const Meta&) { g_.write_double_attribute(key, x); }
  template <int N> void field(const char*, const Eigen::Matrix<double, N, 1>&, const Meta&) {}
  void field(const char* key, bool b, const Meta&) { g_.write_int_attribute(key, b ? 1 : 0); }
  void field(const char* key, const std::string& s, const Meta&) { g_.write_string_attribute(key, s); }
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int>>>
  void field(const char* key, Int n, const Meta&) {
    g_.write_int_attribute(key, static_cast<std::int64_t>(n));
  }
  template <class T, std::size_t N>
  void choice(const char* key, const T& value, const Choices<T, N>& table, const Meta&) {
    g_.write_string_attribute(key, choice_name(table, value));
  }
  template <std::size_t N>
  void choice(const char* key, const std::string& value, const Names<N>&, const Meta&) {
    g_.write_string_attribute(key, value);
  }
  void range_pair(const char* key, double lo, double hi, const Meta&) {
    g_.write_doubles_attribute(key, {lo, hi});
  }
  template <std::size_t N>
  void name_list(const char* key, const std::vector<std::string>& names, const Names<N>&, std::size_t,
                 const Meta&) {
    g_.write_strings_attribute(key, names);
  }
  void both_or_neither(const char* key1, double value1, const char* key2, double value2, const Meta&) {
    g_.write_double_attribute(key1, value1);
    g_.write_double_attribute(key2, value2);
  }
  template <std::size_t G> void signed_groups(const char*, const std::array<SignedGroup, G>&, const Meta&) {}
  template <class Fields> void section(const char*, const char*, Fields&&) {}
  template <class Check> void check(const char*, Check&&) {}

private:
  H5Group& g_;
};

/// Writes the scalar settings of `config` as attributes of `group`.
template <class Config> void write_setting_attributes(H5Group& group, const Config& config) {
  H5AttributeArchive archive(group);
  describe(archive, const_cast<Config&>(config)); // the archive only reads
}

} // namespace bipedmc
