#include "design/gain_design.hpp"
#include "design/sampled_data_bound.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <Eigen/Cholesky>

#include "control/lyapunov_design.hpp"
#include "control/sliding_mode_controller.hpp"
#include "control/torque_distribution.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/thread_count.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"

namespace bipedmc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Box points handed to a thread at a time: one costs ~reference_points reduced dynamics, cheap
/// enough that scheduling them one by one would show.
constexpr int kChunk = 16;

/// "[0.4, 0, 0.1, 0.1, 0.1]" with 4 significant digits.
std::string format_vec(const Vec5& v) {
  std::ostringstream out;
  out.precision(4);
  out << "[";
  for (int i = 0; i < kNumLinks; ++i)
    out << (i ? ", " : "") << v[i];
  out << "]";
  return out.str();
}

std::string describe_errors(const RelativeErrors& e) {
  return "m = " + format_vec(e.m) + ", I = " + format_vec(e.I) + ", l = " + format_vec(e.l) +
         ", d = " + format_vec(e.d);
}

double reference_time(const DspReference& reference, int j, int n) {
  return reference.duration() * j / (n - 1); // the grid of max_nu_along_reference
}

/// Objective of a target, maximised by the search (K_min is minimised: its negative).
double objective(const BoxPointEvaluation& e, int target) {
  if (target < kTargetKMin) return e.max_abs_delta_D[target - kTargetDeltaD];
  if (target == kTargetKMin) return -e.min_K_diag;
  return e.max_C_eta[target - kTargetCEta];
}

double target_time(const BoxPointEvaluation& e, int target) {
  if (target < kTargetKMin) return e.delta_D_time[target - kTargetDeltaD];
  if (target == kTargetKMin) return e.min_K_time;
  return e.C_eta_time[target - kTargetCEta];
}

/// The box the compass search moves in: the active parameter coordinates of the sampler.
struct SearchBox {
  std::vector<int> coords;
  std::vector<double> lo, hi;
};

SearchBox search_box(const CampaignStudy& study, const Sampler& sampler) {
  SearchBox box;
  for (int c : sampler.active_coordinates()) {
    if (c >= kNumSampledParams) continue; // initial state errors play no role along the reference
    const double b = sampler.bounds()[static_cast<size_t>(c)];
    box.coords.push_back(c);
    box.lo.push_back(study.uncertainty.side == BoundSide::kOneSided ? 0.0 : -b);
    box.hi.push_back(b);
  }
  return box;
}

/// Shared state of one design run.
class Designer {
public:
  Designer(const CampaignStudy& study, const DesignConfig& design, int threads,
           const SensingErrorBound& sensing)
      : study_(study), cfg_(design), reference_(study.reference), sampler_(make_sampler(study, design)),
        box_(search_box(study, sampler_)), threads_(threads), sensing_(sensing) {}

  GainDesignResult run() {
    const auto start = std::chrono::steady_clock::now();
    GainDesignResult r;
    r.samples = cfg_.samples;
    r.reference_points = cfg_.reference_points;
    r.threads = threads_;
    r.sigma_kept = cfg_.keep_sigma;
    r.sensing = sensing_;
    for (int q = 0; q < kNumDesignTargets; ++q)
      r.worst[static_cast<size_t>(q)].searched = q == kTargetKMin ? kInf : -kInf;

    // 1. Every box sample along the reference: Delta_D and K (eta plays no role yet).
    const long n = cfg_.samples;
    std::vector<std::array<double, kNumSampled>> points(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i)
      points[static_cast<size_t>(i)] = sampler_.sample(i);
    std::vector<BoxPointEvaluation> evals(static_cast<size_t>(n));
    evaluate_all(points, Vec5::Zero(), evals);
    check_reachable(points, evals, "box sample");
    for (long i = 0; i < n; ++i) {
      const auto& e = evals[static_cast<size_t>(i)];
      for (int q = 0; q < kTargetCEta; ++q)
        consider(r.worst[static_cast<size_t>(q)], q, e, points[static_cast<size_t>(i)], i);
      r.worst_abs_K = r.worst_abs_K.cwiseMax(e.max_abs_K);
    }
    for (int q = 0; q < kTargetCEta; ++q)
      r.worst[static_cast<size_t>(q)].sampled = r.worst[static_cast<size_t>(q)].searched;

    // 2. Compass search from the worst sample of every Delta_D,k and of K_min.
    for (int q = 0; q < kTargetCEta; ++q)
      search(r, q, Vec5::Zero(), 0, kTargetCEta);

    // 3. eta and K_min from the worst cases, with their margins.
    for (int k = 0; k < kNumLinks; ++k)
      r.eta[k] = cfg_.eta_margin * r.worst[static_cast<size_t>(kTargetDeltaD + k)].searched;
    const double worst_K = r.worst[kTargetKMin].searched;
    if (!(worst_K > 0.0)) {
      std::ostringstream msg;
      msg << "the sliding condition (20) cannot hold for any sigma: (C C_hat^-)_ii reaches " << worst_K
          << " <= 0 at t = " << r.worst[kTargetKMin].time << " s for the box point "
          << describe_errors(relative_errors_of(r.worst[kTargetKMin].at))
          << " (the switching term pushes s the wrong way there); shrink the uncertainty box";
      throw DesignRefused(DesignRefused::Kind::kNoKMin, msg.str());
    }
    r.k_min_raw = cfg_.k_min_margin * worst_K;
    r.k_min = std::min(r.k_min_raw, 2.0); // a smaller lower bound stays a lower bound

    // 4. (|C_hat| eta)_i over the samples with the designed eta, then its compass search.
    evaluate_all(points, r.eta, evals);
    for (long i = 0; i < n; ++i)
      for (int q = kTargetCEta; q < kNumDesignTargets; ++q)
        consider(r.worst[static_cast<size_t>(q)], q, evals[static_cast<size_t>(i)],
                 points[static_cast<size_t>(i)], i);
    for (int q = kTargetCEta; q < kNumDesignTargets; ++q)
      r.worst[static_cast<size_t>(q)].sampled = r.worst[static_cast<size_t>(q)].searched;
    for (int q = kTargetCEta; q < kNumDesignTargets; ++q)
      search(r, q, r.eta, kTargetCEta, kNumDesignTargets);
    for (int i = 0; i < kNumCoords; ++i)
      r.C_eta[i] = r.worst[static_cast<size_t>(kTargetCEta + i)].searched;
    for (int q = 0; q < kNumDesignTargets; ++q)
      r.worst[static_cast<size_t>(q)].improved_by_search =
          r.worst[static_cast<size_t>(q)].searched != r.worst[static_cast<size_t>(q)].sampled;

    // 5. sigma from (20), nu_i and alpha from (21).
    design_sigma_nu_alpha(r);
    r.evaluations = evaluations_;
    r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

private:
  static Sampler make_sampler(const CampaignStudy& study, const DesignConfig& design) {
    try {
      return design_sampler(study, design);
    } catch (const std::exception& e) {
      throw DesignRefused(DesignRefused::Kind::kBadInput, std::string("cannot sample the box: ") + e.what());
    }
  }

  void evaluate_all(const std::vector<std::array<double, kNumSampled>>& points, const Vec5& eta,
                    std::vector<BoxPointEvaluation>& out) {
    const long n = static_cast<long>(points.size());
    out.resize(points.size());
    parallel_for_samples(n, LoopSchedule{threads_, kChunk}, [&](long i) {
      out[static_cast<size_t>(i)] = evaluate_box_point(
          study_, reference_, relative_errors_of(points[static_cast<size_t>(i)]), eta, cfg_.reference_points);
    });
    evaluations_ += n;
  }

  /// Refuses with the first unreachable point, in order, naming its errors and the time.
  static void check_reachable(const std::vector<std::array<double, kNumSampled>>& points,
                              const std::vector<BoxPointEvaluation>& evals, const char* what) {
    long bad = 0, first = -1;
    for (size_t i = 0; i < evals.size(); ++i) {
      if (evals[i].reachable) continue;
      if (first < 0) first = static_cast<long>(i);
      ++bad;
    }
    if (first < 0) return;
    const auto& e = evals[static_cast<size_t>(first)];
    std::ostringstream msg;
    msg << "the reference cannot be reached on the whole uncertainty box: " << what << " " << first << " ("
        << describe_errors(relative_errors_of(points[static_cast<size_t>(first)]))
        << ") fails at t = " << e.failure_time << " s: " << e.failure << "; " << bad << " of " << evals.size()
        << " points unreachable.  Shrink the box (l, d bounds) or change the reference";
    throw DesignRefused(DesignRefused::Kind::kUnreachable, msg.str());
  }

  /// A target's value as the objective the search maximises, and back (K_min: negated).
  static double as_objective(double v, int target) { return target == kTargetKMin ? -v : v; }

  /// Takes point e as the worst case of `target` when strictly worse (the first one wins, so the
  /// order of evaluation decides ties: deterministic).  `sample` < 0 for a searched point.
  static void consider(DesignWorstCase& w, int target, const BoxPointEvaluation& e,
                       const std::array<double, kNumSampled>& at, long sample) {
    const double v = objective(e, target);
    if (!(v > as_objective(w.searched, target))) return;
    w.searched = as_objective(v, target);
    w.at = at;
    w.time = target_time(e, target);
    if (sample >= 0) w.sample = sample;
  }

  /// Compass (pattern) search maximising objective(target) from its current worst point: each
  /// sweep tries +-step on every active coordinate (clamped to the box), evaluated in parallel,
  /// moves to the best improvement or halves every step; stops when the budget cannot pay a
  /// sweep or every step is below 1/64 of its range.  Every evaluated point also updates the
  /// worst cases of targets [first, last).
  void search(GainDesignResult& r, int target, const Vec5& eta, int first, int last) {
    DesignWorstCase& w = r.worst[static_cast<size_t>(target)];
    const int k = static_cast<int>(box_.coords.size());
    if (k == 0 || w.sample < 0) return;
    std::vector<double> step(static_cast<size_t>(k));
    for (int j = 0; j < k; ++j)
      step[static_cast<size_t>(j)] =
          0.25 * (box_.hi[static_cast<size_t>(j)] - box_.lo[static_cast<size_t>(j)]);
    std::array<double, kNumSampled> current = w.at;
    double current_value = as_objective(w.searched, target);
    std::vector<std::array<double, kNumSampled>> candidates(static_cast<size_t>(2 * k));
    std::vector<BoxPointEvaluation> evals(static_cast<size_t>(2 * k));
    int spent = 0;
    while (spent + 2 * k <= cfg_.worst_case_evaluations) {
      bool any_step = false;
      for (int j = 0; j < k; ++j) {
        const auto jj = static_cast<size_t>(j);
        any_step = any_step || step[jj] > (box_.hi[jj] - box_.lo[jj]) / 64.0;
        for (int sgn = 0; sgn < 2; ++sgn) {
          auto& cand = candidates[static_cast<size_t>(2 * j + sgn)];
          cand = current;
          const auto c = static_cast<size_t>(box_.coords[jj]);
          cand[c] = std::clamp(cand[c] + (sgn == 0 ? step[jj] : -step[jj]), box_.lo[jj], box_.hi[jj]);
        }
      }
      if (!any_step) break;
      evaluate_all(candidates, eta, evals);
      spent += 2 * k;
      check_reachable(candidates, evals, "box point of the worst-case search");
      int best = -1;
      for (int q = 0; q < 2 * k; ++q) {
        const double v = objective(evals[static_cast<size_t>(q)], target);
        if (v > current_value && (best < 0 || v > objective(evals[static_cast<size_t>(best)], target)))
          best = q;
      }
      for (int q = 0; q < 2 * k; ++q)
        for (int t = first; t < last; ++t)
          consider(r.worst[static_cast<size_t>(t)], t, evals[static_cast<size_t>(q)],
                   candidates[static_cast<size_t>(q)], -1);
      if (best >= 0) {
        current = candidates[static_cast<size_t>(best)];
        current_value = objective(evals[static_cast<size_t>(best)], target);
      } else {
        for (double& s : step)
          s *= 0.5;
      }
    }
    w.evaluations = spent;
  }

  void design_sigma_nu_alpha(GainDesignResult& r) const {
    const ControllerConfig& base = study_.controller;
    const double K = r.k_min;
    const double nu_t = cfg_.nu_target;
    for (int i = 0; i < kNumCoords; ++i) {
      const double c_eta = r.C_eta[i];
      // The disturbance the switching term must cover: the model's (|C_hat| eta)_i plus what the
      // sensing adds, d_i (design/sensing_error.hpp); the switching gain stays K (c_eta + sigma_i).
      const double d = r.sensing.disturbance[i];
      if (cfg_.keep_sigma) {
        r.sigma[i] = base.sigma[i];
      } else if (d == 0.0) {
        // (20): nu_i = c_eta / (K (c_eta + sigma_i)) = nu_t  <=>  sigma_i = c_eta (1 / (K nu_t) - 1);
        // when K nu_t >= 1 even sigma_i = 0 gives nu_i = 1/K <= nu_t.
        r.sigma[i] = std::max(0.0, c_eta * (1.0 / (K * nu_t) - 1.0));
      } else {
        // nu_i = (c_eta + d) / (K (c_eta + sigma_i)) = nu_t  <=>  sigma_i = (c_eta + d) / (K nu_t) - c_eta.
        r.sigma[i] = std::max(0.0, (c_eta + d) / (K * nu_t) - c_eta);
      }
      // nu_i of (20) at the worst (|C_hat| eta)_i: nu grows with it, so this is the max over the box.
      r.nu[i] = c_eta + d > 0.0 ? (c_eta + d) / (K * (c_eta + r.sigma[i])) : 0.0;
      if (!(r.nu[i] < 1.0)) {
        std::ostringstream msg;
        msg << "keep_sigma: the sliding condition (20) cannot hold for coordinate "
            << kCoordNames[static_cast<size_t>(i)] << ": nu = " << r.nu[i]
            << " >= 1 with sigma = " << r.sigma[i] << " and the box's worst (|C_hat| eta) = " << c_eta
            << ", K_min = " << K
            << "; (20) needs sigma > (1/K_min - 1)(|C_hat| eta) = " << (1.0 / K - 1.0) * c_eta
            << " (or drop keep_sigma)";
        throw DesignRefused(DesignRefused::Kind::kInfeasible, msg.str());
      }
    }
    // (21), times alpha_safety; alpha_from_nu refuses nu >= 1 (excluded above).
    r.alpha = alpha_from_nu(r.nu, base.epsilon, base.alpha_safety);
    for (int i = 0; i < kNumCoords; ++i) {
      r.alpha_kept[static_cast<size_t>(i)] = r.nu[i] == 0.0; // (21) bounds nothing: keep the study's
      if (r.alpha_kept[static_cast<size_t>(i)]) r.alpha[i] = base.alpha[i];
    }
    const Vec3 gain = r.C_eta + r.sigma;
    for (int i = 0; i < kNumCoords; ++i) {
      double off = 0.0;
      for (int j = 0; j < kNumCoords; ++j)
        if (j != i) off += r.worst_abs_K(i, j) * gain[j];
      r.coupling[i] = gain[i] > 0.0 ? off / (K * gain[i]) : 0.0;
    }
    r.controller = base;
    r.controller.eta = r.eta;
    r.controller.k_min = r.k_min;
    r.controller.sigma = r.sigma;
    r.controller.alpha = r.alpha;
    r.controller.alpha_from_epsilon = false;
  }

  const CampaignStudy& study_;
  const DesignConfig& cfg_;
  DspReference reference_;
  Sampler sampler_;
  SearchBox box_;
  int threads_;
  SensingErrorBound sensing_;
  long evaluations_ = 0;
};

} // namespace

std::string design_target_name(int target) {
  if (target < kTargetKMin)
    return std::string("delta_D[") + kLinkNames[static_cast<size_t>(target - kTargetDeltaD)] + "]";
  if (target == kTargetKMin) return "K_min";
  return std::string("C_eta[") + kCoordNames[static_cast<size_t>(target - kTargetCEta)] + "]";
}

const char* design_target_unit(int target) {
  if (target < kTargetKMin) return "N m";
  if (target == kTargetKMin) return "-";
  return target - kTargetCEta == kTrunk ? "rad/s^2" : "m/s^2";
}

Sampler design_sampler(const CampaignStudy& study, const DesignConfig& design) {
  return Sampler(study.campaign.design, study.uncertainty, design.samples, study.campaign.seed);
}

ReferencePointEvaluation evaluate_reference_point(const ControllerConfig& controller, const BipedModel& plant,
                                                  const BipedModel& estimate, const ReferencePoint& ref) {
  ReferencePointEvaluation out;
  const InverseKinematics ik = inverse_kinematics(plant.params, ref.p);
  const InverseKinematics ik_hat = inverse_kinematics(estimate.params, ref.p);
  if (ik.status != KinematicStatus::kOk || ik_hat.status != KinematicStatus::kOk) {
    out.reachable = false;
    out.failure = ik.status != KinematicStatus::kOk
                      ? std::string("plant: ") + to_string(ik.status)
                      : std::string("estimated model: ") + to_string(ik_hat.status);
    return out;
  }
  // The loop's view (as BipedRecorder in src/sim/biped_recorder.cpp): the plant exactly on the reference,
  // both models evaluated at the plant's (theta, theta_dot) -- what the controller measures.
  ReducedDynamics rd, rd_hat, rd_own;
  const Vec5 theta_dot = joint_velocity(task_jacobian(plant.params, ik.theta),
                                        constraint_jacobian(plant.params, ik.theta), ref.p_dot);
  evaluate_reduced_dynamics(plant, ik.theta, theta_dot, rd);
  evaluate_reduced_dynamics(estimate, ik.theta, theta_dot, rd_hat);
  const Vec3& u = ref.p_ddot; // (15) with e = e_dot = 0, and s = 0 so the switching term k = 0
  // (16): T_hat = C_hat^-(u - B_hat p_dot) + H_hat, or the study's null-space distribution of the
  // same C_hat (T - H_hat) (T_hat + T_null, src/control/README.md).
  const Vec5 T_hat = controller.distribution == TorqueDistribution::kPseudoInverse
                         ? Vec5(pseudo_inverse_apply(rd_hat.C, u - rd_hat.B * ref.p_dot) + rd_hat.h)
                         : distribute_torque(controller.distribution, controller.min_load_share, estimate,
                                             rd_hat, ik.theta, theta_dot, ref.p_dot, u);
  // T* = C^-(u - B p_dot) + H with the true model: exactly p_ddot = u.
  const Vec5 T_star = pseudo_inverse_apply(rd.C, u - rd.B * ref.p_dot) + rd.h;
  out.delta_D = T_hat - T_star;
  // K = C C_hat^- = C C_hat^T (C_hat C_hat^T)^-1 = ((C_hat C_hat^T)^-1 C_hat C^T)^T, by Cholesky.
  const Mat3 CCt_hat = rd_hat.C * rd_hat.C.transpose();
  out.K = CCt_hat.llt().solve(rd_hat.C * rd.C.transpose()).transpose();
  // C_hat of (20) at the estimate's own configuration (the designer's view, as in
  // max_nu_along_reference).
  const Vec5 theta_dot_hat = joint_velocity(task_jacobian(estimate.params, ik_hat.theta),
                                            constraint_jacobian(estimate.params, ik_hat.theta), ref.p_dot);
  evaluate_reduced_dynamics(estimate, ik_hat.theta, theta_dot_hat, rd_own);
  out.C_hat_own = rd_own.C;
  return out;
}

BoxPointEvaluation evaluate_box_point(const CampaignStudy& study, const DspReference& reference,
                                      const RelativeErrors& errors, const Vec5& eta, int reference_points) {
  BoxPointEvaluation out;
  out.min_K_diag = kInf;
  // Plant and estimate as make_setup builds them.
  const BipedParams varied = perturbed(study.robot, errors);
  const bool model_error = study.uncertainty.mode == UncertaintyMode::kModelError;
  const BipedModel plant = make_model(model_error ? study.robot : varied);
  const BipedModel estimate = make_model(model_error ? varied : study.robot);
  for (int j = 0; j < reference_points; ++j) {
    const double t = reference_time(reference, j, reference_points);
    const ReferencePointEvaluation e =
        evaluate_reference_point(study.controller, plant, estimate, reference.at(t));
    if (!e.reachable) {
      out.reachable = false;
      out.failure_time = t;
      out.failure = e.failure;
      return out;
    }
    for (int k = 0; k < kNumLinks; ++k) {
      if (std::abs(e.delta_D[k]) > out.max_abs_delta_D[k] || j == 0) {
        out.max_abs_delta_D[k] = std::abs(e.delta_D[k]);
        out.delta_D_time[k] = t;
      }
    }
    out.max_abs_K = out.max_abs_K.cwiseMax(e.K.cwiseAbs());
    for (int i = 0; i < kNumCoords; ++i) {
      if (e.K(i, i) < out.min_K_diag) {
        out.min_K_diag = e.K(i, i);
        out.min_K_time = t;
      }
    }
    const Vec3 C_eta = e.C_hat_own.cwiseAbs() * eta; // (|C_hat| eta)_i of (20)
    for (int i = 0; i < kNumCoords; ++i) {
      if (C_eta[i] > out.max_C_eta[i] || j == 0) {
        out.max_C_eta[i] = C_eta[i];
        out.C_eta_time[i] = t;
      }
    }
  }
  return out;
}

Vec3 max_nu_over_samples(const CampaignStudy& study, const DesignConfig& design,
                         const ControllerConfig& controller, int threads) {
  threads = thread_count(threads);
  const Sampler sampler = design_sampler(study, design);
  const DspReference reference(study.reference);
  const long n = design.samples;
  std::vector<Vec3> nu(static_cast<size_t>(n), Vec3::Zero());
  std::vector<std::string> failure(static_cast<size_t>(n));
  const bool model_error = study.uncertainty.mode == UncertaintyMode::kModelError;
  parallel_for_samples(n, LoopSchedule{threads, kChunk}, [&](long i) {
    const RelativeErrors e = relative_errors_of(sampler.sample(i));
    const BipedModel estimate = make_model(model_error ? perturbed(study.robot, e) : study.robot);
    try {
      nu[static_cast<size_t>(i)] =
          max_nu_along_reference(estimate, controller, reference, design.reference_points);
    } catch (const DesignError& err) {
      failure[static_cast<size_t>(i)] = err.what(); // reported in index order below, not the first to throw
    }
  });
  Vec3 worst = Vec3::Zero();
  for (long i = 0; i < n; ++i) {
    if (!failure[static_cast<size_t>(i)].empty())
      throw DesignRefused(DesignRefused::Kind::kUnreachable,
                          "box sample " + std::to_string(i) + ": " + failure[static_cast<size_t>(i)]);
    for (int c = 0; c < kNumCoords; ++c) {
      const double v = nu[static_cast<size_t>(i)][c];
      if (std::isnan(v) || v > worst[c]) worst[c] = std::isnan(worst[c]) ? worst[c] : v;
    }
  }
  return worst;
}

GainDesignResult design_gains(const CampaignStudy& study, const DesignConfig& design, int threads) {
  threads = thread_count(threads);
  // A controller that cannot see its own boundary layer through its sensors is refused before
  // any design (src/design/README.md, "Sensing").
  const SensingErrorBound sensing = sensing_error_bound(study, design.reference_points);
  if (const std::string problem = boundary_layer_problem(sensing, study); !problem.empty())
    throw DesignRefused(DesignRefused::Kind::kSensing, problem);
  GainDesignResult r = Designer(study, design, threads, sensing).run();
  // A design that holds in continuous time but whose boundary layer the study's sampled
  // controller cannot follow is refused (src/design/README.md, "Sampled-data control").
  const SampledDataBound b = sampled_data_bound(r, r.controller, study.implementation);
  if (!b.holds) {
    std::ostringstream msg;
    msg << "at implementation.control_rate = " << study.implementation.control_rate << " Hz (delay "
        << study.implementation.delay << " periods) the designed boundary layer is unstable under "
        << "zero-order hold: h lambda_i must stay below " << b.limit << ", lambda = K_ii alpha_i ((|C_hat| "
        << "eta)_i + sigma_i) = [" << b.lambda.transpose() << "] 1/s needs f_c >= " << b.min_control_rate
        << " Hz; widen controller.epsilon to >= [" << b.epsilon_needed.transpose()
        << "] (alpha of (21) scales as 1/epsilon) or raise implementation.control_rate";
    throw DesignRefused(DesignRefused::Kind::kSampledData, msg.str());
  }
  return r;
}

} // namespace bipedmc
