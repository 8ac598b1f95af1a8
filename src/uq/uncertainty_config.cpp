#include "uq/uncertainty_config.hpp"

namespace bipedmc {

const char* to_string(SamplingDesign d) {
  return choice_name(kSamplingDesignChoices, d);
}

const char* to_string(BoundSide s) {
  return choice_name(kBoundSideChoices, s);
}

} // namespace bipedmc
