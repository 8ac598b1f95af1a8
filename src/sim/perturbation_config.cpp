#include "sim/perturbation_config.hpp"

namespace bipedmc {

const char* to_string(UncertaintyMode mode) {
  return mode == UncertaintyMode::kModelError ? "model_error" : "plant_variation";
}

} // namespace bipedmc
