// One fixed parameter error of a simulation, and which side of the loop it is applied to.
// Units are SI.
#pragma once

#include "base/describe.hpp"
#include "model/biped_params.hpp"

namespace bipedmc {

/// Which side of the loop the parameter error is applied to.
enum class UncertaintyMode {
  kModelError,     ///< the paper's: plant = nominal, controller estimate = (1 + E) nominal
  kPlantVariation, ///< controller = nominal, plant = (1 + E) nominal
};
inline constexpr Choices<UncertaintyMode, 2> kUncertaintyModeChoices = {
    {{"model_error", UncertaintyMode::kModelError}, {"plant_variation", UncertaintyMode::kPlantVariation}}};
inline const char* to_string(UncertaintyMode mode) {
  return choice_name(kUncertaintyModeChoices, mode);
}

/// One fixed parameter error, used by `simulate`.  Relative errors are signed:
/// the study gives magnitudes E in [0, 1) and a direction +1 or -1 per group.
struct PerturbationConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  RelativeErrors errors; ///< signed relative errors, all zero by default
};

/// [perturbation] of a study file: errors.<group> = direction_<group> * E_<group>.
template <class Archive> void describe(Archive& a, PerturbationConfig& p) {
  a.choice(
      "mode", p.mode, kUncertaintyModeChoices,
      {"", "model_error: controller estimate = (1 + E) nominal; plant_variation: plant = (1 + E) nominal"});
  a.signed_groups(
      "direction",
      std::array<SignedGroup, 4>{{{"m", &p.errors.m, "relative error magnitudes E of the link masses"},
                                  {"I", &p.errors.I, "relative error magnitudes E of the link inertias"},
                                  {"l", &p.errors.l, "relative error magnitudes E of the link lengths"},
                                  {"d", &p.errors.d, "relative error magnitudes E of the CoM offsets"}}},
      {"1", "", range::kUnitFraction});
}

} // namespace bipedmc
