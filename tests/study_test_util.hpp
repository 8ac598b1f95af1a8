// What the study reader accepts, read off its own "unknown key" message: the tests that check
// that every accepted key is written, documented and compared use it, so that they do not
// trust the description they test.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "io/study_file.hpp"

namespace bipedmc::test {

/// The keys the reader allows in `table` ("" for the root; "reference.x_h" for an inline
/// table), in its order, from the "(allowed: ...)" list of the error an unknown key gets.
inline std::vector<std::string> allowed_keys(const std::string& table) {
  std::string text = "zzz_unknown = 1\n";
  if (!table.empty()) {
    const auto dot = table.find('.');
    text = dot == std::string::npos
               ? "[" + table + "]\n" + text
               : "[" + table.substr(0, dot) + "]\n" + table.substr(dot + 1) + " = { zzz_unknown = 1 }\n";
  }
  try {
    parse_study(text, "probe.toml");
  } catch (const StudyError& e) {
    const std::string what = e.problem();
    const auto open = what.find("(allowed: ");
    if (open == std::string::npos) return {};
    std::vector<std::string> keys;
    std::istringstream list(what.substr(open + 10, what.rfind(')') - open - 10));
    std::string key;
    while (std::getline(list, key, ','))
      keys.push_back(key.substr(key.find_first_not_of(' ')));
    return keys;
  }
  return {};
}

} // namespace bipedmc::test
