// One fixed parameter error of a simulation, and which side of the loop it is applied to.
// Units are SI.
#pragma once

#include "model/biped_params.hpp"

namespace bipedmc {

/// Which side of the loop the parameter error is applied to.
enum class UncertaintyMode {
  kModelError,     ///< the paper's: plant = nominal, controller estimate = (1 + E) nominal
  kPlantVariation, ///< controller = nominal, plant = (1 + E) nominal
};
inline const char* to_string(UncertaintyMode mode) {
  return mode == UncertaintyMode::kModelError ? "model_error" : "plant_variation";
}

/// One fixed parameter error, used by `simulate`.  Relative errors are signed:
/// the study gives magnitudes E in [0, 1) and a direction +1 or -1 per group.
struct PerturbationConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  RelativeErrors errors; ///< signed relative errors, all zero by default
};

} // namespace bipedmc
