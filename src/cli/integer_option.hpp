// Integer command-line options read the way the study file reads integers: the whole text a
// decimal integer, no sign where the range is non-negative, no wrap-around or saturation,
// inside a range stated in the message.  CLI11's own numeric options accept "-3" for an
// unsigned (it wraps to 2^64 - 3) and print their range as "0.000000 to 1797693...".
#pragma once

#include <charconv>
#include <limits>
#include <string>
#include <system_error>
#include <type_traits>

#include <CLI/CLI.hpp>

namespace bipedmc::cli {

/// Largest --threads any command takes (0 = all cores).
inline constexpr int kMaxThreads = 4096;

/// `text` as an Int in [lo, hi]; throws CLI::ValidationError "OPTION: must be an integer in
/// [lo, hi], got 'text'" (CLI11 prints it on one line, exit status 2).
template <class Int> Int parse_integer(const std::string& option, const std::string& text, Int lo, Int hi) {
  Int value{};
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first; // from_chars takes no '+'
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (text.empty() || ec != std::errc() || ptr != last || value < lo || value > hi) {
    throw CLI::ValidationError(option, "must be an integer in [" + std::to_string(lo) + ", " +
                                           std::to_string(hi) + "], got '" + text + "'");
  }
  return value;
}

/// An integer option in [lo, hi] stored into `target`; `on_set` (optional) runs after it.
template <class Int, class OnSet = void (*)()>
CLI::Option* add_integer_option(
    CLI::App* sub, const std::string& flags, Int& target, Int lo, Int hi, const std::string& doc,
    OnSet on_set = [] {}) {
  static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>);
  const std::string name = flags.substr(0, flags.find(','));
  CLI::Option* opt = sub->add_option_function<std::string>(
      flags,
      [&target, lo, hi, name, on_set](const std::string& text) {
        target = parse_integer<Int>(name, text, lo, hi);
        on_set();
      },
      doc + " [integer in " + std::to_string(lo) + " .. " + std::to_string(hi) + "]");
  opt->type_name("INT");
  return opt;
}

} // namespace bipedmc::cli
