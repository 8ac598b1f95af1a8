// Plain configuration structs of a study, with their defaults.  Filled from a study
// file by io/study_file.hpp and written back into every HDF5 file as attributes.
// Units are SI (m, kg, s, N, N m, rad).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "model/biped_params.hpp"
#include "model/types.hpp"

namespace bipedmc {

/// Which side of the loop the parameter error is applied to.
enum class UncertaintyMode {
  kModelError,     ///< the paper's: plant = nominal, controller estimate = (1 + E) nominal
  kPlantVariation, ///< controller = nominal, plant = (1 + E) nominal
};
const char* to_string(UncertaintyMode mode);

/// One fixed parameter error, used by `simulate`.  Relative errors are signed:
/// the study gives magnitudes E in [0, 1) and a direction +1 or -1 per group.
struct PerturbationConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  RelativeErrors errors; ///< signed relative errors, all zero by default
};

/// Switching function of the sliding mode controller.
enum class Switching {
  kTanh, ///< (18), smooth
  kSign, ///< (17), discontinuous
};
const char* to_string(Switching s);

/// How the controller chooses, among all torques T with the same C_hat (T - H_hat), the one it
/// applies.  C_hat is 3x5, so two torque directions (its null space) leave the motion of the
/// estimated model unchanged and only shift the ground reactions between the feet
/// (src/control/README.md, "Torque distribution in the null space").
enum class TorqueDistribution {
  kPseudoInverse,    ///< the paper's C_hat^- = C_hat^T (C_hat C_hat^T)^-1: least ||T - H_hat||
  kFrictionOptimal,  ///< both feet at the friction ratio of the total ground force (the CoM bound)
  kMinActuatorTorque ///< least ||tau|| of the physical actuator torques
};
const char* to_string(TorqueDistribution d);

/// Gains of the sliding mode controller (14)-(18) and of its Lyapunov design (20)-(21).
/// Consistent reading of the paper's indices (src/control/README.md):
///  eta (5) bounds the torque-space uncertainty |Delta_D,k| <= eta_k, sigma (3) is a margin
///  in the sliding-variable space, alpha (3) the tanh slope, epsilon (3) the boundary layer.
struct ControllerConfig {
  Vec3 Lambda = Vec3::Constant(30.0); ///< diagonal of Lambda [1/s]; K_d = 2 Lambda, K_p = Lambda^2
  Vec3 alpha = Vec3::Constant(100.0); ///< tanh slopes [s/m] (x_h, y_h), [s/rad] (theta_3)
  Vec3 sigma = Vec3(5.0, 5.0, 20.0);  ///< robustness margin [m/s^2] (x_h, y_h), [rad/s^2] (theta_3)
  Vec5 eta = (Vec5() << 60.0, 20.0, 30.0, 10.0, 10.0).finished(); ///< torque-space bound [N m]
  Vec3 epsilon = Vec3(0.02, 0.02, 0.05);                          ///< boundary-layer widths [m/s], [rad/s]
  double k_min = 0.9; ///< lower bound K_min of C Chat^- used in (20) [-]
  Switching switching = Switching::kTanh;
  bool alpha_from_epsilon = false; ///< choose alpha through (21) from epsilon
  double alpha_safety = 1.1;       ///< alpha = alpha_safety * (21)'s bound, > 1
  TorqueDistribution distribution = TorqueDistribution::kPseudoInverse;
  /// Smallest share of the total normal ground force each foot must carry under the
  /// friction-optimal and min-actuator-torque distributions, in (0, 0.5): both planned normal
  /// forces stay > 0 [-].
  double min_load_share = 0.05;
};

/// Boundary data of one coordinate's quintic over the DSP [unit, unit/s, unit/s^2].
struct QuinticBoundary {
  double start = 0.0, end = 0.0;
  double v_start = 0.0, v_end = 0.0;
  double a_start = 0.0, a_end = 0.0;
};

/// DSP reference p_d(t) = (x_h, y_h, theta_3): one quintic per coordinate (C^2 at
/// both ends by construction, src/reference/README.md for the design and its numbers).
struct ReferenceConfig {
  double duration = 0.1; ///< DSP duration [s]
  // Defaults: the design of src/reference/README.md.
  QuinticBoundary x_h{0.31, 0.41, 0.85, 1.00, 1.0, -1.0};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary y_h{0.42, 0.435, 0.00, 0.25, 5.5, 2.5};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary theta_3{0.05, 0.00, 0.00, -0.35, 5.0, 5.0}; ///< [rad], [rad/s], [rad/s^2]
};

/// Initial state of the plant relative to the reference at t = 0.
struct InitialStateConfig {
  Vec3 p_error = Vec3::Zero();     ///< p(0) - p_d(0) [m, m, rad]
  Vec3 p_dot_error = Vec3::Zero(); ///< p_dot(0) - p_dot_d(0) [m/s, m/s, rad/s]
};

/// Odeint stepper and tolerances.
struct IntegratorConfig {
  /// "dopri5" (Dormand-Prince 5(4), dense output), "cash_karp" (5(4)), "fehlberg78" (7(8)),
  /// "rosenbrock4" (stiff, dense output, finite-difference Jacobian), "rk4" (fixed step dt_fixed)
  std::string stepper = "dopri5";
  /// Default dopri5 at 1e-7: the cheapest choice of the work-precision study that keeps max|e|
  /// to 1e-6 relative and mu to 1e-5 absolute (results/work_precision.md).
  double abs_tol = 1e-7;    ///< absolute tolerance of the error-controlled stepper
  double rel_tol = 1e-7;    ///< relative tolerance
  double dt_output = 1e-3;  ///< uniform output grid [s]
  double dt_fixed = 1e-5;   ///< step of the fixed-step stepper [s]
  long max_steps = 2000000; ///< steps before the integration counts as failed
};

/// Sampling design of a campaign over the unit hypercube (src/campaign/README.md).
enum class SamplingDesign {
  kRandom,         ///< independent uniform points, one counter-based stream per sample
  kLatinHypercube, ///< one point per stratum and dimension
  kSobol,          ///< Sobol' sequence (Boost.Random) with a random digital shift from the seed
  kCorners,        ///< vertices of the box: all 2^k, or a balanced two-level orthogonal array
};
const char* to_string(SamplingDesign d);

/// Whether a relative error is drawn from [-E, +E] or, as the paper's phi_hat = (1 + E) phi, [0, E].
enum class BoundSide { kSymmetric, kOneSided };
const char* to_string(BoundSide s);

/// The uncertainty box a campaign samples: per link and group a relative bound E >= 0.
struct UncertaintyConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  BoundSide side = BoundSide::kSymmetric;
  RelativeErrors bound{Vec5::Constant(0.4), Vec5::Constant(0.4), Vec5::Constant(0.1), Vec5::Constant(0.1)};
  /// Optional symmetric bounds of the initial state error (DSP starts right after an
  /// impact); zero bounds are not sampled.  [m, m, rad] and [m/s, m/s, rad/s].
  Vec3 p_error_bound = Vec3::Zero();
  Vec3 p_dot_error_bound = Vec3::Zero();
};

/// How many samples, drawn how, and run on how many threads.
struct CampaignConfig {
  long samples = 1000;         ///< N; replaced by the (epsilon, delta) bound when target_epsilon > 0
  double target_epsilon = 0.0; ///< probabilistic worst case: P(metric > max) <= epsilon ...
  double target_delta = 0.0;   ///< ... with confidence 1 - delta; N >= ln(1/delta) / ln(1/(1 - epsilon))
  unsigned long long seed = 1; ///< seed of every random stream of the campaign
  SamplingDesign design = SamplingDesign::kRandom;
  int threads = 0;                  ///< 0: all cores
  int block = 128;                  ///< samples per block written to disk at once
  double mu_limit = 0.4;            ///< friction coefficient the report counts exceedances of
  int worst_case_starts = 3;        ///< k worst samples the worst-case search starts from
  int worst_case_evaluations = 200; ///< simulations per start of the worst-case search
};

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

/// Gain-box design of `bipedmc tune` (src/tune/README.md).
enum class GainDesign {
  kGrid,           ///< full factorial of grid_points levels per varied factor
  kLatinHypercube, ///< gain_sets points, one per stratum of every varied factor
};
const char* to_string(GainDesign d); ///< "grid", "lhs": the [tune] design key's values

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

/// A complete study: everything needed to reproduce a run.
struct StudyConfig {
  std::string name = "unnamed";
  std::string description;
  BipedParams robot = table1_params(); ///< nominal robot (Table 1 unless overridden)
  PerturbationConfig perturbation;
  ControllerConfig controller;
  ReferenceConfig reference;
  InitialStateConfig initial;
  IntegratorConfig integrator;
  UncertaintyConfig uncertainty;
  CampaignConfig campaign;
  TuneConfig tune; ///< read by `bipedmc tune` only
  DesignConfig design;
  std::string source_path; ///< study file it was read from
  std::string source_text; ///< the study file's text, stored in every output
};

} // namespace bipedmc
