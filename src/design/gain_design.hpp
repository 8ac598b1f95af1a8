// `bipedmc design`: the Lyapunov design (20)-(21) over a study's whole uncertainty box.
// eta and K_min are estimated as worst cases over box samples plus a compass search, then sigma
// and alpha follow from (20) and (21).  The maths and every decision: src/design/README.md.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "base/errors.hpp"
#include "base/types.hpp"
#include "config/campaign_study.hpp"
#include "design/design_config.hpp"
#include "design/sensing_error.hpp"
#include "model/biped_model.hpp"
#include "model/biped_params.hpp"
#include "reference/dsp_reference.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// Why the design cannot be given (exit status 2 of `bipedmc design`); what() is the reason.
class DesignRefused : public RefusalError {
public:
  enum class Kind {
    kUnreachable, ///< a point of the box cannot reach the reference (inverse kinematics fails)
    kNoKMin,      ///< some (C C_hat^-)_ii <= 0: no sigma satisfies (20)
    kInfeasible,  ///< keep_sigma: some nu_i >= 1 with the study's sigma
    kBadInput,    ///< the study's box cannot be sampled
    kSampledData, ///< the study's control rate is below what the designed boundary layer needs
    kSensing,     ///< the sensing error of s reaches the boundary layer (design/sensing_error.hpp)
  };
  DesignRefused(Kind kind, const std::string& what) : RefusalError(what), kind_(kind) {}
  Kind kind() const { return kind_; }

private:
  Kind kind_;
};

/// Plant exactly on one reference point (p = p_d, p_dot = p_dot_d, u = p_ddot_d, s = 0).
struct ReferencePointEvaluation {
  bool reachable = true;
  std::string failure;             ///< when not reachable: which model and its kinematic status
  Vec5 delta_D = Vec5::Zero();     ///< Delta_D = T_hat - T* of (16), both models at the plant's state [N m]
  Mat3 K = Mat3::Identity();       ///< K = C C_hat^- at the plant's state [unit_i / unit_j]
  Mat35 C_hat_own = Mat35::Zero(); ///< C_hat at the estimate's own inverse kinematics, for (20)
};

/// Delta_D, K and C_hat of one reference point for a plant and an estimate (src/design/README.md).
/// T_hat follows controller.distribution (the pseudo-inverse of (16), or its null-space variant
/// with the switching term zero).  Never throws for an unreachable point.
ReferencePointEvaluation evaluate_reference_point(const ControllerConfig& controller, const BipedModel& plant,
                                                  const BipedModel& estimate, const ReferencePoint& ref);

/// One point of the uncertainty box evaluated along the reference (no simulation): at each of
/// the reference times the plant sits exactly on p_d(t) with p_dot = p_dot_d and u = p_ddot_d.
struct BoxPointEvaluation {
  bool reachable = true;
  std::string failure;                 ///< when not reachable: which model and why
  double failure_time = 0.0;           ///< [s]
  Vec5 max_abs_delta_D = Vec5::Zero(); ///< max_t |Delta_D,k|, Delta_D = T_hat - T* of (16) [N m]
  Vec5 delta_D_time = Vec5::Zero();    ///< time of each maximum [s]
  double min_K_diag = 0.0;             ///< min over t and i of (C C_hat^-)_ii [-]
  double min_K_time = 0.0;             ///< [s]
  Mat3 max_abs_K = Mat3::Zero();       ///< max over t of |(C C_hat^-)_ij| [unit_i / unit_j]
  Vec3 max_C_eta = Vec3::Zero();       ///< max_t (|C_hat| eta)_i, C_hat at the estimate's own inverse
                                       ///< kinematics as in max_nu_along_reference [m/s^2, rad/s^2]
  Vec3 C_eta_time = Vec3::Zero();      ///< [s]
};

/// Evaluates box point `errors` (relative errors, applied per uncertainty.mode as make_setup
/// does) at `reference_points` uniform times t_j = duration j / (n - 1).  `eta` only enters
/// max_C_eta.  Never throws for a bad point: `reachable` says whether it could be evaluated.
BoxPointEvaluation evaluate_box_point(const CampaignStudy& study, const DspReference& reference,
                                      const RelativeErrors& errors, const Vec5& eta, int reference_points);

/// The quantities whose worst case over the box the design needs.
enum DesignTarget : int {
  kTargetDeltaD = 0,                       ///< |Delta_D,k|, k = 0..4 (Link), maximised
  kTargetKMin = kTargetDeltaD + kNumLinks, ///< min_i K_ii, minimised
  kTargetCEta = kTargetKMin + 1,           ///< (|C_hat| eta)_i, i = 0..2 (Coord), maximised
  kNumDesignTargets = kTargetCEta + kNumCoords
};

/// "delta_D[rear_shank]", ..., "K_min", "C_eta[x_h]", ...
std::string design_target_name(int target);
/// "N m", "-", "m/s^2", "rad/s^2".
const char* design_target_unit(int target);

/// Worst case of one target: over the box samples, then after the compass search.
struct DesignWorstCase {
  double sampled = 0.0;  ///< worst over the samples (largest; smallest for K_min)
  long sample = -1;      ///< sample index where it was found
  double searched = 0.0; ///< worst over samples and every searched point (never better than sampled)
  bool improved_by_search = false;      ///< the search found a worse point than every sample
  std::array<double, kNumSampled> at{}; ///< the box point of `searched` (the sampler's 26 values)
  double time = 0.0;                    ///< reference time of the worst value [s]
  int evaluations = 0;                  ///< box points this target's search evaluated
};

/// Result of design_gains.
struct GainDesignResult {
  // The design, in the units of ControllerConfig.
  Vec5 eta = Vec5::Zero(); ///< eta_margin * worst |Delta_D,k| [N m]
  double k_min = 0.0;      ///< k_min_margin * worst min_i K_ii (at most 2, the study's limit) [-]
  Vec3 sigma =
      Vec3::Zero();       ///< (20) with max_i nu_i = nu_target, or the study's (keep_sigma) [m/s^2, rad/s^2]
  Vec3 nu = Vec3::Zero(); ///< nu_i of (20) with these gains, max over the box points [-]
  Vec3 alpha = Vec3::Zero(); ///< alpha_safety * (21) [s/m, s/m, s/rad]
  Vec3 C_eta = Vec3::Zero(); ///< worst (|C_hat| eta)_i behind sigma and nu [m/s^2, rad/s^2]
  /// What the controller's sensing adds to the disturbance (20) must cover (issue #29): nu_i =
  /// ((|C_hat| eta)_i + sensing.disturbance_i) / (K_min ((|C_hat| eta)_i + sigma_i)).
  SensingErrorBound sensing;
  ControllerConfig controller; ///< the study's [controller] with eta, k_min, sigma, alpha designed,
                               ///< alpha_from_epsilon = false

  // Where the numbers come from.
  std::array<DesignWorstCase, kNumDesignTargets> worst; ///< indexed by DesignTarget
  Mat3 worst_abs_K = Mat3::Zero();                      ///< max over the samples of max_abs_K
  /// What (20) neglects: sum_{j != i} worst |K_ij| g_j / (K_min g_i), g = (|C_hat| eta) + sigma the
  /// worst switching gains: the off-diagonal push of the other coordinates' switching relative to
  /// the guaranteed diagonal one; (20) is rigorous only while nu_i + coupling_i < 1 [-].
  Vec3 coupling = Vec3::Zero();
  double k_min_raw = 0.0;                    ///< k_min_margin * worst min K_ii before the clamp to 2 [-]
  bool sigma_kept = false;                   ///< keep_sigma was set
  std::array<bool, kNumCoords> alpha_kept{}; ///< nu_i = 0: (21) bounds nothing, the study's alpha_i kept
  long samples = 0;                          ///< box samples evaluated
  int reference_points = 0;                  ///< times per box point
  long evaluations = 0;                      ///< box points evaluated in all (samples twice, plus searches)
  int threads = 1;
  double wall_time = 0.0; ///< [s]
};

/// The design of the study's [design] section over its [uncertainty] box (src/design/README.md).
/// `threads` <= 0: all cores.  The result does not depend on `threads`.  Throws DesignRefused.
GainDesignResult design_gains(const CampaignStudy& study, const DesignConfig& design, int threads);

/// max over the design's box samples of max_nu_along_reference (estimated model of each sample,
/// design.reference_points times) for `controller`: nu_i of (20) of any gain set over the box, e.g.
/// the study's own.  NaN entries where (|C_hat| eta)_i and sigma_i are both 0.  Throws DesignRefused
/// (kUnreachable) like design_gains.
Vec3 max_nu_over_samples(const CampaignStudy& study, const DesignConfig& design,
                         const ControllerConfig& controller, int threads);

/// The box samples the design evaluates: campaign.design and campaign.seed over study.uncertainty
/// with design.samples points.
Sampler design_sampler(const CampaignStudy& study, const DesignConfig& design);

} // namespace bipedmc
