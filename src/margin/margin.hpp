// Robustness margins of a study (src/margin/README.md): how far the uncertainty box can be
// scaled, and each parameter moved alone, before a requirement of [requirements] breaks.
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "margin/margin_config.hpp"
#include "requirements/requirements.hpp"
#include "sim/sensor.hpp"
#include "uq/sampling.hpp"

namespace bipedmc::margin {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Bisection on a scale k (pure: tests drive it with synthetic limit functions)

/// One evaluation of the predicate.
struct BisectionStep {
  double k = 0.0;
  bool pass = false;
};

/// The bracket [k_pass, k_fail] of the margin of a monotone predicate (pass below, fail above).
struct Bracket {
  double k_pass = 0.0;              ///< largest k that passed (0: none, down to k_min)
  double k_fail = kInf;             ///< smallest k that failed (inf: none up to the cap)
  double cap = kInf;                ///< the largest k tried
  bool capped = false;              ///< passes at the cap: the margin is at least cap
  bool below_min = false;           ///< fails even at k_min: the margin is below k_min
  std::vector<BisectionStep> steps; ///< in evaluation order
};

/// Margin of `passes`: evaluated at k_start (<= cap); on a pass k doubles (at most to cap) until
/// a failure or the cap passes; on a failure k halves until a pass or k < k_min.  Then bisection
/// until k_fail - k_pass <= tolerance * k_fail.  Assumes pass for k <= k* and fail above (a
/// non-monotone predicate gives one of its crossings).  Deterministic.
Bracket bisect_margin(const std::function<bool(double)>& passes, double k_start, double cap, double tolerance,
                      double k_min = 1.0 / 1024.0);

/// Bisection inside a known bracket: k_pass passed, k_fail failed (their steps not repeated).
Bracket bisect_bracket(const std::function<bool(double)>& passes, double k_pass, double k_fail, double cap,
                       double tolerance);

/// One change of the answer of a predicate between k_lo and k_hi (k_hi - k_lo <= tolerance k_hi
/// once refined): it passes at k_lo and fails at k_hi (`pass_below`), or the other way round.
struct Change {
  double k_lo = 0.0, k_hi = 0.0;
  bool pass_below = true;
};

/// A predicate that need not be monotone (the control-period axis under differenced encoders:
/// a faster rate can fail where a slower one passes), scanned before it is bisected.
struct Scan {
  Bracket margin;              ///< at the largest passing scan point (capped: the last; below_min: none)
  std::vector<Change> changes; ///< every change between neighbouring scan points, refined, in increasing k
  std::vector<BisectionStep> steps; ///< every evaluation, in order
};

/// Evaluates `passes` at `k_first` and at every k of `grid` (increasing, within (0, cap]), once
/// each; bisects every neighbouring pair whose answers differ down to `tolerance` (relative to
/// the larger k).  The margin is the bracket of the change above the largest passing scan point.
/// Changes narrower than the grid spacing can be missed (two changes between neighbours).
Scan scan_margin(const std::function<bool(double)>& passes, double k_first, const std::vector<double>& grid,
                 double cap, double tolerance);

// ---------------------------------------------------------------------------------------------
// The scaled box and its cap

/// Largest k with every scaled lower bound >= -lower_cap: lower_cap / max E of the 20 parameter
/// bounds for a symmetric box, +inf for a one-sided one (its lower bounds are 0) or no bound.
double physical_cap(const UncertaintyConfig& u, double lower_cap);

/// The parameter axis at scale k: every parameter bound E -> k E, the initial-state bounds 0.
UncertaintyConfig scaled_parameter_box(const UncertaintyConfig& u, double k);
/// The study's box with its parameter bounds scaled: every E -> k E, the initial-state bounds and
/// the implementation factors kept (the box of robust synthesis at box scale k).
UncertaintyConfig scaled_box(const UncertaintyConfig& u, double k);
/// The initial-state axis at scale k: the parameter bounds 0 (nominal plant and estimate),
/// p_error and p_dot_error -> k times the study's, or k times the unit direction of `c` when
/// the study gives none.
UncertaintyConfig scaled_initial_box(const UncertaintyConfig& u, const MarginConfig& c, double k);
/// Whether the study gives initial-state bounds (else the unit direction of [margin] is used).
bool study_has_initial_bounds(const UncertaintyConfig& u);

// ---------------------------------------------------------------------------------------------
// Requirements at one point

/// A point's metrics checked against every requirement.
struct PointCheck {
  std::array<double, kNumSampled> point{};
  SampleMetrics metrics;
  std::string message;   ///< failure reason of the simulation (empty when ok)
  std::vector<char> met; ///< per requirement
  bool all_met = false;
  int first_failed = -1; ///< the first requirement (list order) not met, -1 none
};

/// Simulates the 26 values `v` with the perturbation mode of `box`, the implementation factors
/// `factors` (NaN: the study's) and the sensing noise of `stream`, and checks them.
PointCheck check_point(const CampaignStudy& study, const UncertaintyConfig& box,
                       const std::vector<Requirement>& reqs, const std::array<double, kNumSampled>& v,
                       const FactorValues& factors = no_factors(), const SensingStream& stream = {});
/// The same on given metrics (tests).
PointCheck check_metrics(const std::vector<Requirement>& reqs, const SampleMetrics& m);

/// Signed violation of requirement q: > 0 violated (metric - limit, limit - min F_y, nu - 1,
/// 1 - alpha margin; -min F_y for contact_kept), +inf for a NaN metric or a sample without a
/// complete DSP (and contact lost for contact_kept).  What the worst-case search maximises.
double violation(const Requirement& q, const SampleMetrics& m);

/// The violation the deterministic level's search ranks a point by, from its metrics with the
/// contact held (evaluate_point), as the campaign's search ranks by held_value: the violation of
/// the uncensored values for a run that completed or failed at its contact (a slip's friction
/// is then the motion's, not +inf); +inf for another closed-loop failure; NaN for a design
/// failure (no controller: never the best, the level fails by it all the same).
double held_violation(const Requirement& q, const SampleMetrics& held);

/// The metric a requirement bounds (NaN for contact_kept).
double requirement_value(const Requirement& q, const SampleMetrics& m);

/// "front foot unloads: min F_y = -3.2 N < 10 N" for the first failed requirement of `c`, then
/// " with m3 +92 %, l1 -10 %" (its 3 largest coordinates, relative errors in %, initial errors in
/// mm, mrad, mm/s, mrad/s).  "meets every requirement" when it does.
std::string failure_mode(const std::vector<Requirement>& reqs, const PointCheck& c);
/// " with m3 +92 %, l1 -10 %": the `n` coordinates of v with the largest magnitude (relative to
/// `scale`, per coordinate; 0 scale: skipped).
std::string largest_coordinates(const std::array<double, kNumSampled>& v,
                                const std::array<double, kNumSampled>& scale, int n = 3);

// ---------------------------------------------------------------------------------------------
// One-at-a-time margins on an arbitrary predicate (tests) and on the study

/// The 24 one-at-a-time items: parameters 0..19 (storage order) and the groups m, I, l, d.
inline constexpr int kNumOatItems = kNumSampledParams + 4;
/// "m3", ..., "d5", "m (all links)", ...
std::string oat_item_name(int item);
/// The 26 values of item `item` moved alone to relative error e (a group: its 5 links).
std::array<double, kNumSampled> oat_point(int item, double e);

/// One item in one direction.
struct OatMargin {
  int item = 0;
  int direction = 1;   ///< +1 or -1
  double start = 0.0;  ///< first |e| tried
  double cap = 0.0;    ///< largest |e| tried (lower_cap below, oat_max above)
  Bracket bracket;     ///< in |e|
  int breaks = -1;     ///< requirement failing at k_fail (-1: none, capped)
  std::string failure; ///< failure_mode at k_fail
};

/// The 48 bisections of `passes(point)` over |e| in parallel (`threads`, each serial: the result
/// does not depend on the thread count).  `tick(done)` after each on the calling thread.
std::vector<OatMargin>
one_at_a_time(const std::function<PointCheck(const std::array<double, kNumSampled>&)>& check,
              const std::vector<Requirement>& reqs, const UncertaintyConfig& u, const MarginConfig& c,
              int threads, const std::function<void(long)>& tick = {});

// ---------------------------------------------------------------------------------------------
// The margin study

/// A deterministic level: corners, then the NLopt search per requirement, stopped at the first
/// failure found.
struct DeterministicLevel {
  double k = 0.0;
  bool pass = true;
  int evaluations = 0;
  std::string found_by;       ///< "corner m+ I- l+ d-" / "search of mu_required" / "" (pass)
  PointCheck worst;           ///< the failing point (pass: the point of largest violation seen)
  int worst_requirement = -1; ///< requirement of the largest violation (pass), or binding one
  double worst_violation = -kInf;
  /// Every distinct point of the level that violates a requirement, held (held_violation > 0)
  /// or as the robot runs: the corners that fail, each requirement's search best and the first
  /// failing point of its search, in that order (the cuts of robust synthesis,
  /// src/synthesis/README.md).  Empty when the level passes.
  std::vector<PointCheck> violators;
};

/// A probabilistic level: N samples of the scaled box (same seed and N at every k: paired).
struct ProbabilisticLevel {
  double k = 0.0;
  YieldVerdict verdict;
  std::vector<long> met; ///< per requirement
  std::array<long, kNumSimStatus> status{};
};

/// The margin along one axis: the parameter box, the initial state, or an implementation axis
/// (the control period at the study's box, the computation delay at the study's rate and box).
struct AxisMargin {
  std::string axis; ///< "parameters", "initial_state", "control_period" or "delay"
  /// What k = 1 is: 1 for the box axes; the control period h_1 [s] of the control-period axis
  /// (k = h / h_1), one control period [periods] of the delay axis (k = delay).
  double unit = 1.0;
  UncertaintyConfig unit_box; ///< the box at k = 1
  double cap = kInf;
  std::string cap_reason;
  // deterministic
  /// Implementation axes: the limit k -> 0 (the continuous-time law, no delay) failed at its
  /// worst case, so no rate or delay makes the box pass and no bisection ran (det_fail is it).
  bool limit_fails = false;
  Bracket det;
  std::vector<DeterministicLevel> det_levels; ///< in evaluation order
  DeterministicLevel det_fail;                ///< the level at det.k_fail (when it failed)
  // the control-period axis only (issue #29): the rate axis is not monotone under differenced
  // encoders, so its deterministic margin is scanned (k = 1 and k = 4^j k_min up to the cap)
  // before it is bisected
  /// Every change of the deterministic answer between neighbouring scan points, refined, in
  /// increasing k (det is the one above the largest passing point).
  std::vector<Change> det_changes;
  /// Some faster rate fails where a slower one passes (a change with pass_below false), and why.
  bool faster_fails = false;
  std::string faster_fails_reason;
  double box_scale = 1.0; ///< the scale of the study's parameter box this axis ran at
  /// The same axis on smaller boxes, deterministic only: at the parameter axis's k*_det when the
  /// study's box gives no minimum rate, and for the nominal robot (box scale 0, one simulation
  /// per level), so that a box that fails at every rate still says which rate would do.
  std::vector<AxisMargin> smaller_boxes;
  // probabilistic (empty when the study has no yield)
  bool has_prob = false;
  Bracket prob_pass;                           ///< pass vs not pass (fail or inconclusive)
  Bracket prob_not_fail;                       ///< not fail (pass or inconclusive) vs fail
  std::vector<ProbabilisticLevel> prob_levels; ///< sorted by k
};

struct MarginResult {
  std::vector<Requirement> requirements;
  PointCheck nominal;
  AxisMargin parameters;
  AxisMargin initial;
  AxisMargin control_period; ///< minimum control rate f_1 / k* (implementation axis)
  AxisMargin delay;          ///< largest computation delay k* periods (implementation axis)
  bool initial_from_study = false;
  std::vector<OatMargin> oat;
  long simulations = 0;
  int threads = 1;
  unsigned long long seed = 0;
  long samples = 0;
  double wall_time = 0.0;
};

/// Which phases run and how.
struct MarginOptions {
  int threads = 1;
  unsigned long long seed = 0;
  bool progress = true;
  bool parameters = true, oat = true, initial = true; ///< the phases (axes) that run
  /// The implementation axes (src/margin/README.md): off unless asked (`--only`) or the study
  /// runs a sampled controller (implementation.control_rate > 0; `bipedmc margin` sets them).
  bool control_rate = false, delay = false;
  bool deterministic = true, probabilistic = true; ///< the kinds of margin on each axis
};

/// Every margin of `study` (its [requirements] must state at least one requirement; the
/// probabilistic margins need its yield).  Throws RefusalError otherwise.  A stop request
/// (g_stop_signal) throws SearchInterrupted.
MarginResult run_margins(const CampaignStudy& study, const MarginConfig& c, const MarginOptions& o);

/// One deterministic level, what each box axis's bisection evaluates at one k: the corners of
/// `box` (the 16 structured ones, or the 2^6 initial-state vertices when `initial_axis`), then
/// the campaign's worst-case search (nlopt_worst_case_search: DIRECT-L, then BOBYQA, ranked by
/// the values with the contact held) per requirement from its worst corner, c.evaluations
/// simulations each, to the end of its budget; the level's worst point is that of the largest
/// violation of the first requirement violated (src/margin/README.md).  Throws
/// SearchInterrupted on a stop request.
DeterministicLevel deterministic_level(const CampaignStudy& study, const MarginConfig& c,
                                       const MarginOptions& o, const UncertaintyConfig& box,
                                       bool initial_axis, double k);

/// Control rate of k = 1 on the control-period axis: the study's implementation.control_rate, or
/// [margin] control_rate_unit for a continuous-time study [Hz].
double control_rate_of_unit(const CampaignStudy& study, const MarginConfig& c);
/// Largest k of the control-period axis: min(k_max, duration f_1) (a period longer than the DSP
/// is refused by the study reader).
double control_period_cap(const CampaignStudy& study, const MarginConfig& c);
/// Whether the study fails at its own implementation on an implementation axis: the control
/// period axis with k* < 1 or a failing level at the study's own rate (k = 1) for a sampled study;
/// the delay axis with k* below the study's delay.
bool fails_own_implementation(const CampaignStudy& study, const MarginResult& r);

/// The result as JSON text and as a markdown summary.
std::string margin_json(const CampaignStudy& study, const MarginConfig& c, const MarginResult& r);
std::string margin_markdown(const CampaignStudy& study, const MarginConfig& c, const MarginResult& r);
/// "the controller tolerates k* = 1.52 x the study's box; the first failure is ...".
std::string headline_sentence(const MarginResult& r);

} // namespace bipedmc::margin
