// Settings of `bipedmc design` (src/design/README.md).
#pragma once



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

} // namespace bipedmc
