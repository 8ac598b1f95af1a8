// Robust gain synthesis of `bipedmc synthesize` (src/synthesis/README.md): the gains that meet
// every requirement of [requirements] at the worst case the tool can find in the study's box,
// by outer approximation over scenarios of the box, with the evidence stored beside them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "campaign/point.hpp"
#include "config/campaign_study.hpp"
#include "margin/margin.hpp"
#include "margin/margin_config.hpp"
#include "requirements/requirements.hpp"
#include "synthesis/gain_variables.hpp"
#include "synthesis/outer_approximation.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// A normalised violation that is not a number (a design failure, a closed-loop failure the
/// contact cannot hold) or infinite enters the finite program as this penalty; a finite one is
/// clamped to [-kViolationCap, kViolationCap], so that a failure stays worse than any violation
/// a motion shows, and both are finite so that NLopt's models stay defined.  (A cap of 10 limits
/// saturated on the lab robot's first scenarios, mu = 4.4 against 0.4, and left the inner step
/// without a slope: 100 limits do not.)
inline constexpr double kPenalty = 1000.0;
inline constexpr double kViolationCap = 100.0;

/// One scenario of the set S: a point of the box and where it came from.
struct Scenario {
  Point point;
  /// Seed of its sensing-noise stream (point.stream of it): synthesis.seed for the
  /// common-random-number samples, so that no tuning sample shares a noise stream with the
  /// verification campaign (campaign.seed); campaign.seed for the corners and found points
  /// (stream 0, as the campaign's search evaluates them).
  std::uint64_t noise_seed = 0;
  int iteration = -1; ///< the outer iteration whose adversary found it (-1: the first set)
  std::string origin; ///< "corner m+ I- l+ d-", "sample 7", "parameters search", "initial-state search"
};

/// The first scenario set S_0: the 16 structured corners of the parameter box (initial errors 0,
/// the study's implementation, stream 0), then M common-random-number samples of the box with
/// their implementation factors and their noise streams (Sampler(campaign.design, box, M,
/// synthesis.seed), stream j of seed synthesis.seed).
std::vector<Scenario> first_scenarios(const CampaignStudy& study, const SynthesisConfig& c);

/// The held-out check of the final gains: the study's own campaign (campaign.samples samples of
/// campaign.seed, which the synthesis never saw: its samples use synthesis.seed), each sample's
/// requirements as `bipedmc campaign` evaluates them.
struct Verification {
  long samples = 0;
  std::vector<long> met;                    ///< per requirement
  std::array<long, kNumSimStatus> status{}; ///< per status
  long all_met = 0;
  bool has_target = false;
  YieldVerdict yield;
  /// k*_det of `bipedmc margin` on each axis (NaN: not run): parameters, initial state, and for
  /// a sampled controller the control period (k* as the period factor, f_min = rate / k*) and
  /// the delay (periods).
  bool has_margins = false;
  double k_parameters = 0.0, k_initial = 0.0, k_control_period = 0.0, k_delay = 0.0;
  bool capped_parameters = false, capped_initial = false;
  std::string margin_headline;
  long simulations = 0;
};

/// When no certified gains were found: what binds, where, and what would make it feasible.
struct Infeasibility {
  int requirement = -1;      ///< the requirement of the largest violation at the final gains
  double violation = 0.0;    ///< its normalised violation (violation / |limit|)
  std::string where;         ///< "search of mu_required with m3 +40 %, ..."
  double needed_limit = 0.0; ///< the limit that the final gains would meet (the worst value found)
  std::string statement;     ///< one paragraph for the report
};

struct SynthesisResult {
  std::vector<GainVariable> variables;
  std::vector<Requirement> requirements; ///< of the study's gains (names and scales of the columns)
  std::vector<double> scales;            ///< |limit| per requirement (1 when none), the normalisation
  std::vector<Scenario> scenarios;       ///< the final set, S_0 first
  Result oa;
  std::vector<double> y;        ///< the final variables (the last iteration's)
  ControllerConfig gains;       ///< the final gains
  double velocity_filter = 0.0; ///< the final implementation.velocity_filter [s] (the study's unless varied)
  bool certified = false;       ///< the last adversary found no violation
  Infeasibility infeasibility;  ///< when not certified
  Verification verification;
  long simulations = 0;  ///< every simulation of the synthesis and its verification
  bool complete = false; ///< the run ended (certified, cap, or stuck) and was verified
};

struct SynthesisOptions {
  int threads = 1;
  bool progress = true;
  /// Called after every outer iteration with the state so far (the file's checkpoint).
  std::function<void(const SynthesisResult&)> checkpoint;
  /// Run the held-out verification at the end (verify_gains); off for the points of a front,
  /// whose chosen gains are verified once (box_scale_front.hpp).
  bool verify = true;
};

/// Refusals before anything runs (StudyError naming the key, exit 2): no [requirements], the
/// variables (validate_gain_variables), synthesis.seed equal to campaign.seed.
void validate_synthesis(const CampaignStudy& study, const SynthesisConfig& c);

/// The synthesis.  `resume`, when given, is the state of an interrupted run of the same study
/// (read_synthesis): it continues from its last complete iteration and ends as the uninterrupted
/// run.  Throws SearchInterrupted on a stop request (the checkpoint keeps what was complete).
SynthesisResult synthesize(const CampaignStudy& study, const SynthesisConfig& c, const MarginConfig& mc,
                           const SynthesisOptions& o, const SynthesisResult* resume = nullptr);

/// The held-out check of gains: `sy` is the study with the gains to check.  The study's own
/// campaign (campaign.samples of campaign.seed), and when `certified` and c.verify_margins the
/// k*_det of `bipedmc margin` on every axis the study has.
Verification verify_gains(const CampaignStudy& sy, const SynthesisConfig& c, const MarginConfig& mc,
                          const SynthesisOptions& o, bool certified);

/// The normalised constraint values of one scenario's metrics (held, the contact held) under
/// requirements `reqs` (of the candidate's gains): held_violation / scale, kPenalty for NaN/inf.
std::vector<double> scenario_constraints(const std::vector<Requirement>& reqs,
                                         const std::vector<double>& scales, const SampleMetrics& held);

/// Text of the result for stdout / the report.
std::string synthesis_summary(const CampaignStudy& study, const SynthesisConfig& c, const SynthesisResult& r);

} // namespace bipedmc::synthesis
