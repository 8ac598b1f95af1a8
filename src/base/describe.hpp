// The vocabulary of a setting's description (src/config/README.md).  Each config struct
// describes its fields once, next to the struct, in a visitor
//
//   template <class Archive> void describe(Archive& a, XxxConfig& c) {
//     a.field("key", c.key, {"unit", "one-line doc", range::kPositive});
//     ...
//   }
//
// and every consumer of the schema is an archive over that description: the TOML reader
// (io/study_file.cpp), the TOML writer (io/study_writer.cpp), the Markdown schema
// (io/study_schema.cpp, `bipedmc schema`) and field-wise equality (config/study_equality.hpp).
// This header knows nothing of TOML, HDF5 or JSON: module headers include it freely.
//
// An archive provides:
//   field(key, value, Meta)                   double, integer, bool, std::string, Vec3, Vec5
//   choice(key, value, table, Meta)           enum / bool / std::string named by a Choices table
//   range_pair(key, lo, hi, Meta)             a number (lo = hi) or [lo, hi] with lo <= hi
//   name_list(key, names, table, min, Meta)   array of >= min distinct names of `table`
//   both_or_neither(k1, v1, k2, v2, Meta)     two numbers given together; 0 (both) = not given
//   signed_groups(direction, groups, Meta)    magnitudes E per group times a direction, +1 or -1
//                                             (one for all groups, or a table per group)
//   section(key, doc, fields)                 a sub-table; fields(sub_archive) describes it
//   check(doc, problem)                       a cross-field check: problem() returns the
//                                             offending key and message, or an empty message
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>

#include "base/types.hpp"

namespace bipedmc {

/// Shortest decimal form that reads back (strtod) as `x`: "-3", "0.1", "1e-10".
inline std::string format_number(double x) {
  char buf[32];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

/// The interval a number must lie in.  Each end is open or closed and may be infinite.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool contains(double x) const {
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }

  /// "finite", "> 0", "in [0, 1)", "in [0, 10000]", ...: the condition without "must be".
  std::string condition() const {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (lo == -kInf && hi == kInf) return "finite";
    if (hi == kInf) return std::string(lo_open ? "> " : ">= ") + bound(lo);
    if (lo == -kInf) return std::string(hi_open ? "< " : "<= ") + bound(hi);
    return std::string("in ") + (lo_open ? "(" : "[") + bound(lo) + ", " + bound(hi) + (hi_open ? ")" : "]");
  }

  /// A bound as a reader writes it: whole numbers below 10^6 in full (10000, not 1e+04).
  static std::string bound(double x) {
    if (x == std::floor(x) && std::abs(x) < 1e6) return std::to_string(static_cast<long>(x));
    return format_number(x);
  }

  /// "must be > 0", "must be in [0, 1)", ...: the reader's message.
  std::string describe() const { return "must be " + condition(); }
};

/// The ranges settings use.
namespace range {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr Interval kFinite{};
inline constexpr Interval kPositive{0.0, kInf, true, false};
inline constexpr Interval kNonNegative{0.0, kInf, false, false};
inline constexpr Interval kAtLeastOne{1.0, kInf, false, false};
inline constexpr Interval kAtLeastTwo{2.0, kInf, false, false};
inline constexpr Interval kAboveOne{1.0, kInf, true, false};
inline constexpr Interval kUnitFraction{0.0, 1.0, false, true}; ///< [0, 1), relative error magnitudes
inline constexpr Interval kSignedUnit{-1.0, 1.0, true, true};   ///< (-1, 1), signed relative errors
inline constexpr Interval kOpenUnit{0.0, 1.0, true, true};      ///< (0, 1), probabilities
inline constexpr Interval kUnitHalfOpen{0.0, 1.0, true, false}; ///< (0, 1]
/// [lo, hi] and (lo, hi]: the plausible ranges of physical settings and gains, so that a
/// typo of a few orders of magnitude (m = 1e300, sigma = 1e200) is refused with its range
/// instead of running into overflow or a meaningless result.
constexpr Interval closed(double lo, double hi) {
  return {lo, hi, false, false};
}
constexpr Interval left_open(double lo, double hi) {
  return {lo, hi, true, false};
}
} // namespace range

/// Unit, one-line documentation, allowed range and "not given" value of one setting.
struct Meta {
  const char* unit = ""; ///< SI unit, "1" dimensionless, "" for non-numbers
  const char* doc = "";  ///< one line
  Interval range{};      ///< numbers (and each entry of a vector) must lie in it
  double not_given = std::numeric_limits<double>::quiet_NaN(); ///< value meaning "absent" (not written)
};

/// Names of the values of an enum (or of a bool, or of a string setting): the one table
/// its to_string, the reader, the writer and the schema use.
template <class T, std::size_t N> using Choices = std::array<std::pair<const char*, T>, N>;

/// Names of a setting whose value is the name itself (integrator.stepper, tune objectives).
template <std::size_t N> using Names = std::array<const char*, N>;

/// The names of a Choices table, in its order (a name_list over the choices of a setting).
template <class T, std::size_t N> constexpr Names<N> choice_names(const Choices<T, N>& table) {
  Names<N> names{};
  for (std::size_t i = 0; i < N; ++i)
    names[i] = table[i].first;
  return names;
}

/// The name of `value` in `table`, "unknown" when it has none.
template <class T, std::size_t N> const char* choice_name(const Choices<T, N>& table, const T& value) {
  for (const auto& [name, choice] : table) {
    if (choice == value) return name;
  }
  return "unknown";
}

/// Prefix of a message about entry i (0-based) of an array of n: "element 2 of 5: ".
inline std::string element_label(int i, int n) {
  return "element " + std::to_string(i + 1) + " of " + std::to_string(n) + ": ";
}

/// Result of a check hook: the key (relative to the section; dotted from the root for a
/// study-wide check) and the problem, empty when the check passes.
struct Problem {
  std::string key, message;
};

/// One group of signed_groups(): its key and its signed values (magnitude * direction).
struct SignedGroup {
  const char* key;
  Vec5* values;
  const char* doc; ///< one line, of the magnitude
};

} // namespace bipedmc
