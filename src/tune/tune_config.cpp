#include "tune/tune_config.hpp"

namespace bipedmc {

const char* to_string(GainDesign d) {
  return choice_name(kGainDesignChoices, d);
}

} // namespace bipedmc
