#include "config/study_config.hpp"

namespace bipedmc {

const char* to_string(UncertaintyMode mode) {
  return mode == UncertaintyMode::kModelError ? "model_error" : "plant_variation";
}

const char* to_string(Switching s) { return s == Switching::kTanh ? "tanh" : "sign"; }

} // namespace bipedmc
