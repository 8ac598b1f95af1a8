// Settings of `bipedmc tune` (src/tune/README.md).  Units are SI.
#pragma once

#include <limits>
#include <string>
#include <vector>
#include "model/types.hpp"

namespace bipedmc {

/// Gain-box design of `bipedmc tune` (src/tune/README.md).
enum class GainDesign {
  kGrid,           ///< full factorial of grid_points levels per varied factor
  kLatinHypercube, ///< gain_sets points, one per stratum of every varied factor
};
// "grid", "lhs": the [tune] design key's values
inline const char* to_string(GainDesign d) {
  switch (d) {
  case GainDesign::kGrid: return "grid";
  case GainDesign::kLatinHypercube: return "lhs";
  }
  return "unknown";
}

/// Range [lo, hi] of a scale factor applied to a base [controller] vector; lo == hi fixes it.
struct ScaleRange {
  double lo = 1.0, hi = 1.0; ///< [-]
  bool varied() const { return lo < hi; }
};

/// `bipedmc tune`: a gain box around the study's [controller], every gain set run on the same
/// perturbation samples (common random numbers), and the constraints of the recommendation
/// (src/tune/README.md).
struct TuneConfig {
  GainDesign design = GainDesign::kLatinHypercube;
  long gain_sets = 64;         ///< Latin hypercube: design points (the base gain set comes on top)
  int grid_points = 3;         ///< grid: levels per varied factor, >= 2
  bool log_spacing = false;    ///< levels / strata uniform in log(factor) instead of the factor
  bool include_base = true;    ///< gain set 0 = the study's own gains (every factor 1)
  ScaleRange lambda_scale;     ///< factor on controller.Lambda
  ScaleRange sigma_scale;      ///< factor on controller.sigma
  ScaleRange eta_scale;        ///< factor on controller.eta
  ScaleRange epsilon_scale;    ///< factor on controller.epsilon (alpha from (21): alpha_from_epsilon)
  ScaleRange alpha_scale;      ///< factor on controller.alpha (only without alpha_from_epsilon)
  unsigned long long seed = 1; ///< seed of the Latin hypercube of gain sets
  long samples = 100;          ///< M perturbation samples per gain set, the same for every set
  /// Scale of the tracking error e = max_i max_t |e_i| / tracking_scale_i [m, m, rad]:
  /// the default reads it in mm (x_h, y_h) and mrad (theta_3).
  Vec3 tracking_scale = Vec3::Constant(1e-3);
  double mu_max = 0.0; ///< constraint on the worst-case required mu; 0: campaign.mu_limit
  double tau_max = std::numeric_limits<double>::infinity(); ///< constraint on every peak |tau_j| [N m]
  long max_failures = 0;                                    ///< constraint: samples whose status is not ok
  bool require_lyapunov = false;     ///< constraint: realized nu_i < 1 of (20) on every sample
  double nu_design_max = 1.0;        ///< constraint: design nu_i of (20) <= this on every sample
  std::string objective = "e_worst"; ///< minimised among the gain sets meeting the constraints
  /// Objectives of the Pareto set (all minimised), names of src/tune/tune_objectives.hpp.
  std::vector<std::string> pareto = {"e_worst", "mu_worst", "tau_peak"};
};

} // namespace bipedmc
