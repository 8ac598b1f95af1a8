#include "io/damage_note.hpp"

#include <iostream>
#include <mutex>
#include <set>
#include <string>

namespace bipedmc {

void note_damage_unchecked(const H5File& file) {
  static std::mutex mutex;
  static std::set<std::string> noted;
  const std::string note = file.damage_note();
  const std::lock_guard<std::mutex> lock(mutex);
  if (note.empty() || !noted.insert(file.path()).second) return;
  std::cerr << "bipedmc: " << note << "\n";
}

} // namespace bipedmc
