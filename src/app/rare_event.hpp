// The probability that a headline metric is worse than a limit over the study's uncertainty
// box (`bipedmc rare`; src/app/README.md), by subset simulation (src/uq/subset_simulation.hpp)
// when it is too small for plain Monte Carlo.
//
// Subset simulation works on d standard normals z (the box's active coordinates), mapped into
// the box by Sampler::map_normal as the campaign's sampler maps its unit points: u = Phi(z)
// (Phi(L z) for the parameters of a study with correlation_m_I, the Gaussian copula), then each
// coordinate's marginal (E u one-sided, E (2u - 1) symmetric for the uniform default; the
// quantile of a truncated normal or triangular marginal otherwise, src/uq/README.md).
// Y = the metric (negated for low-is-bad metrics); a sample without a value (failed simulation)
// counts as failed (Y = +inf).  Each batch of candidate points is evaluated by evaluate_points
// (Point::free: the study's implementation, noise stream 0): the same result on any thread count.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "config/study_config.hpp"
#include "uq/subset_simulation.hpp"

namespace bipedmc {

struct Headline;

struct RareEventOptions {
  std::string metric; ///< headline metric (report/headline.hpp)
  double limit = 0.0; ///< the event: the metric at or beyond it
  uq::SubsetOptions subset;
  int threads = 0; ///< 0: the study's, 0 there all cores
  bool progress = true;
};

struct RareEvent {
  std::string study_path;
  const Headline* headline = nullptr;
  RareEventOptions options;
  int d = 0;
  std::string distribution; ///< the box's marginals, one line
  bool uniform_independent = true;
  uq::SubsetResult result;
  long without_value = 0; ///< simulations without a value (counted as failures)
  double plain_mc = 0.0;  ///< plain Monte Carlo samples for the same CV (inf: none would)
  int threads = 1;
  double wall_time = 0.0;

  std::string event() const; ///< "mu_required >= 0.270000"
};

/// Estimates the probability.  Throws UsageError for an unknown metric, a non-finite limit or a
/// box without an active coordinate.
RareEvent rare_event(const StudyConfig& study, const RareEventOptions& options);

/// The result as JSON (`bipedmc rare --json`).
nlohmann::ordered_json rare_event_json(const RareEvent& r);

/// The lines `bipedmc rare` prints.
std::string rare_event_text(const RareEvent& r);

} // namespace bipedmc
