// The box-scale front of robust synthesis (src/synthesis/README.md, "Robustness and the front"):
// the synthesis run on the study's parameter box scaled by k, at a grid of k, giving the
// performance objective against robustness; and the robustness objective "box_scale", the
// largest k at which gains are certified, by the grid and then bisection.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "margin/margin_config.hpp"
#include "synthesis/robust_synthesis.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// One synthesis of the front: the study's gains synthesised on the parameter box scaled by k
/// (every bound E -> k E; the initial-state box and the implementation factors the study's).
struct FrontPoint {
  double k = 1.0;
  bool bisection = false; ///< a bisection step of objective box_scale (else a grid point)
  bool certified = false; ///< the run's last adversary found no violation in the box at k
  /// J of the run's last inner solution: the objective of [synthesis] ("change", the sum of the
  /// squared log factors, for objective box_scale)
  double objective = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> y; ///< the run's final variables
  int iterations = 0;
  long scenarios = 0;
  long simulations = 0;
  int binding = -1; ///< not certified: the requirement that binds (Infeasibility::requirement)
};

struct BoxScaleFront {
  std::vector<FrontPoint> points; ///< in the order they ran: the grid, then the bisection
  std::vector<char> pareto;       ///< per point: certified and not dominated (front_pareto)
  /// The point whose run is the result: the largest certified k (the first of equal ones), or
  /// when none is certified the smallest k.
  int chosen = -1;
  /// The largest certified k (NaN: none) and the smallest k above it that was not (NaN: none,
  /// capped at the range's top).  For objective box_scale the bracket of k* to the tolerance.
  double k_certified = std::numeric_limits<double>::quiet_NaN();
  double k_failed = std::numeric_limits<double>::quiet_NaN();
  long simulations = 0; ///< every point's synthesis (not the verification)
  bool complete = false;
};

/// Whether [synthesis] asks for the front: objective box_scale, or box_scale other than 1.
bool front_requested(const SynthesisConfig& c);

/// The grid of k: box_scale_points evenly spaced in [lo, hi] (lo and hi exact), or {lo} for a
/// single scale.
std::vector<double> front_grid(const SynthesisConfig& c);

/// The study with its parameter box scaled by k (margin::scaled_box).
CampaignStudy study_at_box_scale(const CampaignStudy& study, double k);

/// Per point: certified, and no other certified point has a k at least as large and an
/// objective at most as large with one of them strictly better.
std::vector<char> front_pareto(const std::vector<FrontPoint>& points);

struct FrontOutcome {
  BoxScaleFront front;
  /// The chosen point's synthesis in full, with the verification of its gains on the study's
  /// own box (verify_gains of the unscaled study); simulations: every point and the verification.
  SynthesisResult result;
};

/// Called after every point: the front so far and the run of the point just finished.
using FrontCheckpoint = std::function<void(const BoxScaleFront&, const SynthesisResult&)>;

/// The front.  Refuses (StudyError naming synthesis.box_scale) a box scale whose symmetric
/// lower bounds would reach -mc.lower_cap.  `resume`, when given, holds the points of an
/// interrupted run of the same study: they are taken as they are (the sequence of scales is a
/// function of the points before, so a resumed front runs the same scales and ends as the
/// uninterrupted one; the chosen point's run is simulated again when it is not in memory).
/// Throws SearchInterrupted on a stop request.
FrontOutcome synthesize_front(const CampaignStudy& study, const SynthesisConfig& c, const MarginConfig& mc,
                              const SynthesisOptions& o, const FrontCheckpoint& checkpoint,
                              const BoxScaleFront* resume = nullptr);

/// The front's table for stdout / the report.
std::string front_summary(const SynthesisConfig& c, const BoxScaleFront& f);

} // namespace bipedmc::synthesis
