// Settings of `bipedmc tune` (src/tune/README.md).  Units are SI.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// Gain-box design of `bipedmc tune` (src/tune/README.md).
enum class GainDesign {
  kGrid,           ///< full factorial of grid_points levels per varied factor
  kLatinHypercube, ///< gain_sets points, one per stratum of every varied factor
};
inline constexpr Choices<GainDesign, 2> kGainDesignChoices = {
    {{"grid", GainDesign::kGrid}, {"lhs", GainDesign::kLatinHypercube}}};
/// "grid", "lhs": the [tune] design key's values.
inline const char* to_string(GainDesign d) {
  return choice_name(kGainDesignChoices, d);
}

/// [tune] spacing: the value of TuneConfig::log_spacing.
inline constexpr Choices<bool, 2> kSpacingChoices = {{{"linear", false}, {"log", true}}};

/// Names of the objectives of `bipedmc tune`, in the order of TuneObjective
/// (tune/tune_objectives.hpp, whose kTuneObjectiveNames is this table).
inline constexpr Names<9> kTuneObjectiveKeys = {
    "e_worst",    "e_q99",    "mu_worst",        "tau_peak",
    "chattering", "nu_worst", "nu_design_worst", "lyapunov_violations",
    "failures"};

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

/// [tune] of a study file.
template <class Archive> void describe(Archive& a, TuneConfig& c) {
  a.choice("design", c.design, kGainDesignChoices,
           {"", "gain-box design: full factorial grid or Latin hypercube"});
  a.field("gain_sets", c.gain_sets,
          {"", "Latin hypercube: design points (the base gain set comes on top)", range::kPositive});
  a.field("grid_points", c.grid_points, {"", "grid: levels per varied factor", range::kAtLeastTwo});
  a.choice("spacing", c.log_spacing, kSpacingChoices,
           {"", "levels / strata uniform in the factor or in its log"});
  a.field("include_base", c.include_base, {"", "gain set 0 = the study's own gains (every factor 1)"});
  a.range_pair("lambda_scale", c.lambda_scale.lo, c.lambda_scale.hi,
               {"1", "factor on controller.Lambda", range::kPositive});
  a.range_pair("sigma_scale", c.sigma_scale.lo, c.sigma_scale.hi,
               {"1", "factor on controller.sigma", range::kPositive});
  a.range_pair("eta_scale", c.eta_scale.lo, c.eta_scale.hi,
               {"1", "factor on controller.eta", range::kPositive});
  a.range_pair("epsilon_scale", c.epsilon_scale.lo, c.epsilon_scale.hi,
               {"1", "factor on controller.epsilon", range::kPositive});
  a.range_pair("alpha_scale", c.alpha_scale.lo, c.alpha_scale.hi,
               {"1", "factor on controller.alpha (only without alpha_from_epsilon)", range::kPositive});
  a.field("seed", c.seed, {"", "seed of the Latin hypercube of gain sets", range::kNonNegative});
  a.field("samples", c.samples,
          {"", "M perturbation samples per gain set, the same for every set", range::kPositive});
  a.field("tracking_scale", c.tracking_scale,
          {"m, m, rad", "scale of the tracking error e = max_i max_t |e_i| / tracking_scale_i",
           range::kPositive});
  a.field(
      "mu_max", c.mu_max,
      {"1", "constraint on the worst-case required mu; not given: campaign.mu_limit", range::kPositive, 0.0});
  a.field("tau_max", c.tau_max,
          {"N m", "constraint on every peak |tau_j|; not given: none", range::kPositive,
           std::numeric_limits<double>::infinity()});
  a.field("max_failures", c.max_failures,
          {"", "constraint: samples whose status is not ok", range::kNonNegative});
  a.field("require_lyapunov", c.require_lyapunov,
          {"", "constraint: realized nu_i < 1 of (20) on every sample"});
  a.field("nu_design_max", c.nu_design_max,
          {"1", "constraint: design nu_i of (20) <= this on every sample", range::kUnitHalfOpen});
  a.choice("objective", c.objective, kTuneObjectiveKeys,
           {"", "minimised among the gain sets meeting the constraints"});
  a.name_list("pareto", c.pareto, kTuneObjectiveKeys, 2,
              {"", "objectives of the Pareto set (all minimised, distinct)"});
}

} // namespace bipedmc
