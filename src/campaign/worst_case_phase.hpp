// The worst-case search phase of a campaign: once every sample is done, a compass search
// (worst_case_search.hpp) from the worst samples of each objective; its result is stored in the
// campaign file as /worst_case, so that `bipedmc report` only reads (src/campaign/README.md,
// "Worst-case search").
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "campaign/worst_case_result.hpp"
#include "config/campaign_study.hpp"

namespace bipedmc {

struct CampaignData;

/// SIGINT or SIGTERM (g_stop_signal, campaign_runner.hpp) arrived during the search: nothing
/// was stored.
class SearchInterrupted : public std::runtime_error {
public:
  explicit SearchInterrupted(int signal)
      : std::runtime_error("interrupted by signal " + std::to_string(signal)), signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

/// Tracking error relative to the boundary-layer bound 2 eps_i / (e Lambda_i), worst
/// coordinate: max_i max|e_i| / (2 eps_i / (e Lambda_i)) (NaN when every coordinate is NaN).
double tracking_ratio(const CampaignStudy& study, const SampleMetrics& m);

/// One objective of the search: name, one-line description, value of a sample's metrics.
struct SearchObjectiveInfo {
  const char* name;
  const char* description;
  std::function<double(const SampleMetrics&)> f;
};

/// The value the search ranks a point by, from its metrics with the contact held
/// (evaluate_point): the objective for a run that completed or failed at its contact (the
/// uncensored value of the same motion), +inf for another closed-loop failure (a failure is
/// worse than every value: it ends the run), NaN for a design failure (no controller: never
/// the best, so the search stays where the design has an answer; the report counts those).
double held_value(const SearchObjectiveInfo& objective, const SampleMetrics& held);

/// The objectives, in report order: tracking_ratio, mu_required, normal_force_deficit (minus
/// the smaller normal force), peak_tau (largest actuator), nu_realized (largest coordinate).
std::vector<SearchObjectiveInfo> search_objectives(const CampaignStudy& study);

/// The search of a campaign: the 16 structured corners of the parameter box (all upper, all
/// lower and the group corners of m, I, l, d) are evaluated; for each objective the complete
/// samples and the corners are ranked by their value (largest first), and NLopt's DIRECT-L then
/// BOBYQA (nlopt_worst_case_search) of budget worst_case_evaluations runs from the worst, and
/// BOBYQA alone from each of the other worst_case_starts - 1 worst (DIRECT-L is independent
/// of the start: once per objective).  Deterministic and independent of `threads` (0: all cores): the
/// runs are serial, spread over the threads.  Needs this version's metrics.  A stop request
/// (g_stop_signal) ends it early (the caller stores nothing).  `progress`: a progress line on
/// stderr per finished run (src/campaign/progress.hpp).  `d` is a whole campaign (load_campaign)
/// or a header (load_campaign_header), whose samples are then read block by block: the result
/// is the same, and memory does not grow with N.
WorstCaseSearch search_worst_cases(const CampaignData& d, int threads, bool progress = false);

/// Reads the header of the closed campaign file `path`, searches it and stores the result
/// (CampaignFile::store_worst_case).  Throws CampaignRefused when a sample is still pending,
/// SearchInterrupted (nothing stored) when a stop was requested during the search.
WorstCaseSearch add_worst_case_search(const std::string& path, int threads, bool progress = false);

} // namespace bipedmc
