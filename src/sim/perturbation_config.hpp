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

/// One fixed parameter error, used by `simulate`.  Relative errors are signed: the study gives
/// E in (-1, 1) per link and a direction +1 or -1 per group that multiplies them, so a group's
/// errors may be written as magnitudes with one direction (the paper's +-40 %) or signed link by
/// link (any point of a symmetric box, e.g. a searched worst point, and its replay).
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
      std::array<SignedGroup, 4>{{{"m", &p.errors.m, "signed relative errors E of the link masses"},
                                  {"I", &p.errors.I, "signed relative errors E of the link inertias"},
                                  {"l", &p.errors.l, "signed relative errors E of the link lengths"},
                                  {"d", &p.errors.d, "signed relative errors E of the CoM offsets"}}},
      {"1", "", range::kSignedUnit});
}

} // namespace bipedmc
