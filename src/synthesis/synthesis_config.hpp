// [synthesis] of a study: the settings of `bipedmc synthesize`, robust gain synthesis by outer
// approximation (src/synthesis/README.md).  Units are SI.
#pragma once

#include <string>
#include <vector>

#include "base/describe.hpp"
#include "control/controller_config.hpp"
#include "tune/tune_config.hpp"

namespace bipedmc {

namespace synthesis {

/// NLopt's constrained derivative-free methods for the inner step (results/robust_tune/
/// inner_methods.md compares them on the biped).
enum class InnerMethod {
  kCobyla,       ///< NLOPT_LN_COBYLA: linear approximations, inequality constraints natively
  kAuglagBobyqa, ///< NLOPT_AUGLAG with NLOPT_LN_BOBYQA: augmented Lagrangian, quadratic models
  kAuglagCobyla, ///< NLOPT_AUGLAG with NLOPT_LN_COBYLA
  kIsres,        ///< NLOPT_GN_ISRES: evolution strategy, global (seeded: deterministic)
};
inline constexpr Choices<InnerMethod, 4> kInnerMethodChoices = {
    {{"cobyla", InnerMethod::kCobyla},
     {"auglag_bobyqa", InnerMethod::kAuglagBobyqa},
     {"auglag_cobyla", InnerMethod::kAuglagCobyla},
     {"isres", InnerMethod::kIsres}}};
inline const char* to_string(InnerMethod m) {
  return choice_name(kInnerMethodChoices, m);
}

} // namespace synthesis

/// Objectives of the synthesis: names of SynthesisObjective (src/synthesis/gain_variables.hpp).
/// "box_scale" is the robustness objective: the largest scale k of the parameter box at which
/// gains are certified (box_scale_front.hpp).
inline constexpr Names<5> kSynthesisObjectiveKeys = {"change", "tracking_ratio", "mu_required", "peak_tau",
                                                     "box_scale"};

/// Robust gain synthesis: per-coordinate gains (log-scale factors on the study's [controller])
/// that meet every requirement of [requirements] at the worst case of the study's box.
struct SynthesisConfig {
  ScaleRange lambda_scale;       ///< factor on each Lambda_i (i = x_h, y_h, theta_3), independently
  ScaleRange sigma_scale;        ///< factor on each sigma_i
  ScaleRange eta_scale;          ///< factor on each eta_k (actuator order)
  ScaleRange epsilon_scale;      ///< factor on each epsilon_i (alpha from (21): alpha_from_epsilon)
  ScaleRange alpha_scale;        ///< factor on each alpha_i (only without alpha_from_epsilon)
  ScaleRange alpha_safety_scale; ///< factor on alpha_safety (only with alpha_from_epsilon)
  ScaleRange k_min_scale;        ///< factor on K_min of (20)
  /// Range [s] of implementation.velocity_filter, the time constant of the differenced
  /// velocity's filter (velocity = "difference"); 0 0: not varied.  Varied from its lower end.
  double velocity_filter_lo = 0.0, velocity_filter_hi = 0.0;
  /// Minimised subject to the requirements: "change" (sum of squared log factors: the smallest
  /// change of the study's gains that certifies), or the worst over the scenario set of the
  /// tracking ratio, the required mu or the largest peak torque.
  std::string objective = "change";
  synthesis::InnerMethod method = synthesis::InnerMethod::kCobyla; ///< NLopt method of the inner step
  int inner_evaluations = 200; ///< NLopt evaluations (each |S| simulations) per inner step and start
  /// Starts of each inner step: the previous solution, then points spread over the bounds
  /// (outer_approximation.hpp, inner_start_point); the best candidate of all is the step's.
  int inner_starts = 1;
  int iterations = 8;          ///< outer iterations (inner step + adversary) at most
  long samples = 16;           ///< M common-random-number samples in the first scenario set
  unsigned long long seed = 1; ///< seed of those samples (refused equal to campaign.seed)
  /// Simulations of the adversary's search per requirement (0: margin.evaluations).
  int adversary_evaluations = 0;
  /// The adversary also searches the parameters, the initial state and the implementation
  /// factors at once when the box has factors or both kinds of bounds (joint_adversary.hpp).
  bool joint_search = true;
  /// With random sensing noise, the streams the adversary tries at its worst points each
  /// iteration (fresh streams of synthesis.seed); 0: none.
  int adversary_noise_streams = 8;
  /// The inner step asks every normalised violation <= -constraint_margin on its scenarios.
  double constraint_margin = 0.02;
  /// After certification: k*_det of `bipedmc margin` on every axis the study has.
  bool verify_margins = true;
  /// Scale k of the study's parameter box [uncertainty] (every bound E -> k E; the initial-state
  /// box and the implementation factors stay the study's) at which the gains are synthesised:
  /// a number, or [lo, hi] for the front of the objective against k at box_scale_points
  /// evenly spaced scales (box_scale_front.hpp).  The objective "box_scale" maximises k in
  /// [lo, hi]: the grid, then bisection to box_scale_tolerance.
  double box_scale_lo = 1.0, box_scale_hi = 1.0;
  int box_scale_points = 5;          ///< scales of the front's grid when box_scale is [lo, hi]
  double box_scale_tolerance = 0.01; ///< relative width of the bracket of the largest certified k
  /// Structural choices enumerated beside the gains (structure_choices.hpp): every combination
  /// of these [controller] distribution and integral_start values is synthesised, and the best
  /// is the result.  Empty: the study's own value.
  std::vector<std::string> distributions;
  std::vector<std::string> integral_starts;
};

template <class Archive> void describe(Archive& a, SynthesisConfig& c) {
  a.range_pair("lambda_scale", c.lambda_scale.lo, c.lambda_scale.hi,
               {"1", "factor on each controller.Lambda_i, a number (fixed) or [lo, hi]", range::kPositive});
  a.range_pair("sigma_scale", c.sigma_scale.lo, c.sigma_scale.hi,
               {"1", "factor on each controller.sigma_i", range::kPositive});
  a.range_pair("eta_scale", c.eta_scale.lo, c.eta_scale.hi,
               {"1", "factor on each controller.eta_k", range::kPositive});
  a.range_pair("epsilon_scale", c.epsilon_scale.lo, c.epsilon_scale.hi,
               {"1", "factor on each controller.epsilon_i (needs alpha_from_epsilon)", range::kPositive});
  a.range_pair(
      "alpha_scale", c.alpha_scale.lo, c.alpha_scale.hi,
      {"1", "factor on each controller.alpha_i (only without alpha_from_epsilon)", range::kPositive});
  a.range_pair("alpha_safety_scale", c.alpha_safety_scale.lo, c.alpha_safety_scale.hi,
               {"1", "factor on controller.alpha_safety (needs alpha_from_epsilon)", range::kPositive});
  a.range_pair("k_min_scale", c.k_min_scale.lo, c.k_min_scale.hi,
               {"1", "factor on controller.k_min", range::kPositive});
  a.range_pair("velocity_filter", c.velocity_filter_lo, c.velocity_filter_hi,
               {"s", "range of implementation.velocity_filter (velocity = \"difference\"); 0: not varied",
                range::closed(0.0, 1.0)});
  a.choice("objective", c.objective, kSynthesisObjectiveKeys,
           {"", "minimised subject to [requirements]: change (sum of squared log factors) or a worst case; "
                "box_scale: the largest certified box scale k"});
  a.choice("method", c.method, synthesis::kInnerMethodChoices, {"", "NLopt method of the inner step"});
  a.field("inner_evaluations", c.inner_evaluations,
          {"", "NLopt evaluations per inner step and start (each one simulation per scenario)",
           range::closed(1.0, 1e6)});
  a.field("inner_starts", c.inner_starts,
          {"", "starts of each inner step: the previous solution, then points spread over the bounds",
           range::closed(1.0, 100.0)});
  a.field("iterations", c.iterations, {"", "outer iterations at most", range::closed(1.0, 1000.0)});
  a.field("samples", c.samples,
          {"", "common-random-number samples of the first scenario set", range::closed(0.0, 1e5)});
  a.field("seed", c.seed, {"", "seed of those samples (not campaign.seed)", range::kNonNegative});
  a.field("adversary_evaluations", c.adversary_evaluations,
          {"", "simulations of the adversary's search per requirement; 0: margin.evaluations",
           range::closed(0.0, 1e6)});
  a.field("adversary_noise_streams", c.adversary_noise_streams,
          {"",
           "with random sensing noise: noise streams the adversary tries at its worst points per iteration",
           range::closed(0.0, 1000.0)});
  a.field("joint_search", c.joint_search,
          {"", "the adversary also searches parameters, initial state and implementation factors at once"});
  a.field(
      "constraint_margin", c.constraint_margin,
      {"1", "the inner step asks every normalised violation <= -constraint_margin", range::closed(0.0, 1.0)});
  a.field("verify_margins", c.verify_margins,
          {"", "after certification, k*_det of bipedmc margin on every axis the study has"});
  a.range_pair("box_scale", c.box_scale_lo, c.box_scale_hi,
               {"1",
                "scale k of the parameter box (bounds E -> k E): a number, or [lo, hi] for the front of the "
                "objective against k (objective box_scale: the largest certified k)",
                range::kPositive});
  a.field(
      "box_scale_points", c.box_scale_points,
      {"", "scales of the front's grid in box_scale = [lo, hi], evenly spaced", range::closed(2.0, 100.0)});
  a.field("box_scale_tolerance", c.box_scale_tolerance,
          {"1", "objective box_scale: relative width of the bracket of the largest certified k",
           range::closed(1e-4, 0.5)});
  a.name_list(
      "distribution", c.distributions, choice_names(kTorqueDistributionChoices), 0,
      {"", "controller.distribution values to synthesise each (structural choices); empty: the study's"});
  a.name_list(
      "integral_start", c.integral_starts, choice_names(kIntegralStartChoices), 0,
      {"", "controller.integral_start values to synthesise each (structural choices); empty: the study's"});
}

} // namespace bipedmc
