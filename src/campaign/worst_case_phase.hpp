// The worst-case search phase of a campaign: once every sample is done, a compass search
// (worst_case_search.hpp) from the worst samples of each objective; its result is stored in the
// campaign file as /worst_case, so that `bipedmc report` only reads (src/campaign/README.md,
// "Worst-case search").
#pragma once

#include <stdexcept>
#include <string>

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

/// The search of a campaign: for each objective (tracking_ratio, mu_required) the complete
/// samples ranked by their stored objective value (largest first, ties in index order), and a
/// compass search of budget worst_case_evaluations from each of the worst_case_starts worst.
/// Deterministic and independent of `threads` (0: all cores).  Needs this version's metrics.
/// A stop request (g_stop_signal) ends it after the search in flight, with the runs so far.
WorstCaseSearch search_worst_cases(const CampaignData& d, int threads);

/// Loads the closed campaign file `path`, searches it and stores the result
/// (CampaignFile::store_worst_case).  Throws CampaignRefused when a sample is still pending,
/// SearchInterrupted (nothing stored) when a stop was requested during the search.
WorstCaseSearch add_worst_case_search(const std::string& path, int threads);

} // namespace bipedmc
