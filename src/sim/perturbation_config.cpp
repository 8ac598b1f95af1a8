#include "sim/perturbation_config.hpp"

namespace bipedmc {

const char* to_string(UncertaintyMode mode) {
  return choice_name(kUncertaintyModeChoices, mode);
}

} // namespace bipedmc
