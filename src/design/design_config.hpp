// Settings of `bipedmc design` (src/design/README.md).
#pragma once

#include "base/describe.hpp"

namespace bipedmc {

/// `bipedmc design`: worst-case eta and K_min over the [uncertainty] box, then sigma and alpha
/// from (20)-(21) (src/design/README.md).  Box samples use campaign.design and campaign.seed.
struct DesignConfig {
  long samples = 1024;               ///< box samples evaluated along the reference
  int reference_points = 51;         ///< uniform times over the DSP, both ends included (>= 2)
  int worst_case_evaluations = 2000; ///< budget of the compass search per target (0: none)
  double eta_margin = 1.1;           ///< eta_k = eta_margin * worst |Delta_D,k|, >= 1 [-]
  double k_min_margin = 0.95;        ///< K_min = k_min_margin * worst min_i K_ii, in (0, 1] [-]
  double nu_target = 0.9;            ///< sigma makes max_i nu_i of (20) equal to this, in (0, 1) [-]
  bool keep_sigma = false;           ///< keep [controller].sigma and only check nu_i < 1
};

/// [design] of a study file.
template <class Archive> void describe(Archive& a, DesignConfig& d) {
  a.field("samples", d.samples, {"", "box samples evaluated along the reference", range::kPositive});
  a.field("reference_points", d.reference_points,
          {"", "uniform times over the DSP, both ends included", range::kAtLeastTwo});
  a.field("worst_case_evaluations", d.worst_case_evaluations,
          {"", "budget of the compass search per target (0: none)", range::kNonNegative});
  a.field("eta_margin", d.eta_margin, {"1", "eta_k = eta_margin * worst |Delta_D,k|", range::kAtLeastOne});
  a.field("k_min_margin", d.k_min_margin,
          {"1", "K_min = k_min_margin * worst min_i K_ii", range::kUnitHalfOpen});
  a.field("nu_target", d.nu_target, {"1", "sigma makes max_i nu_i of (20) equal to this", range::kOpenUnit});
  a.field("keep_sigma", d.keep_sigma, {"", "keep [controller].sigma and only check nu_i < 1"});
}

} // namespace bipedmc
