// The robustness margins of a study (`bipedmc margin`, Python bipedmc.margin; src/margin/README.md):
// the options resolved from the study and the request, run_margins, and its JSON and Markdown,
// one call for the command line and the Python module (src/app/README.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "config/study_config.hpp"
#include "margin/margin.hpp"

namespace bipedmc {

/// What a caller may set beyond the study's [margin] (0 / -1 / none / "": the study's).
struct MarginRequest {
  long samples = 0;                  ///< samples per probabilistic level (0: margin.samples)
  int evaluations = -1;              ///< NLopt simulations per requirement and level (-1: margin.evaluations)
  std::optional<std::uint64_t> seed; ///< seed of every level's campaign (none: campaign.seed)
  int threads = 0;                   ///< 0: campaign.threads, 0 there all cores
  /// Comma-separated phases: parameters, oat, initial, control_rate, delay ("": all, the last
  /// two when implementation.control_rate > 0).
  std::string only;
  bool progress = true;
};

struct Margins {
  MarginConfig config;
  margin::MarginOptions options;
  margin::MarginResult result;
  std::string json;     ///< margin_json
  std::string markdown; ///< margin_markdown
  /// The study's own box or implementation fails at its worst case (k*_det < 1): exit 1.
  bool fails_own_study = false;
};

/// The margin's deciding point as a study of its own (`margin --write-study`, Python
/// margin(write_study=)): the parameter axis's failing point at k_fail, else the initial-state
/// axis's, else (no axis fails up to its cap) the point of largest violation at the parameter
/// axis's largest k.  Its plant and initial error in [perturbation] and [initial] (signed per
/// link), the study's implementation and seed: the deterministic levels evaluate every point on
/// the sensing stream (campaign.seed, 0), as `bipedmc simulate POINT.toml` runs it, so that the
/// simulation of the written study is the margin's run of that point bit for bit.  Throws UsageError when no
/// box axis ran (--only oat, control_rate, delay).
struct MarginPoint {
  StudyConfig study;
  std::string what; ///< "the parameter box's failing point at k = 0.98 (corner m+ I+ l+ d+)"
};
MarginPoint margin_point(const StudyConfig& study, const Margins& m);

/// Runs the margins.  Throws UsageError for an unknown phase, what run_margins throws (a study
/// without [requirements]: UsageError), SearchInterrupted on a stop request (nothing computed
/// is kept).
Margins margins(const StudyConfig& study, const MarginRequest& request);

} // namespace bipedmc
