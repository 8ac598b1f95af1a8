// The worst-case search phase of a campaign: once every sample is done, a compass search
// (worst_case_search.hpp) from the worst samples of each objective; its result is stored in the
// campaign file as /worst_case, so that `bipedmc report` only reads (src/campaign/README.md,
// "Worst-case search").
#pragma once

#include <string>

#include "campaign/sample_metrics.hpp"
#include "campaign/worst_case_result.hpp"
#include "config/study_config.hpp"

namespace bipedmc {

struct CampaignData;

/// Tracking error relative to the boundary-layer bound 2 eps_i / (e Lambda_i), worst
/// coordinate: max_i max|e_i| / (2 eps_i / (e Lambda_i)) (NaN when every coordinate is NaN).
double tracking_ratio(const StudyConfig& study, const SampleMetrics& m);

/// The search of a campaign: for each objective (tracking_ratio, mu_required) the complete
/// samples ranked by their stored objective value (largest first, ties in index order), and a
/// compass search of budget worst_case_evaluations from each of the worst_case_starts worst.
/// Deterministic and independent of `threads` (0: all cores).  Needs this version's metrics.
WorstCaseSearch search_worst_cases(const CampaignData& d, int threads);

/// Loads the closed campaign file `path`, searches it and stores the result
/// (CampaignFile::store_worst_case).  Throws CampaignRefused when a sample is still pending.
WorstCaseSearch add_worst_case_search(const std::string& path, int threads);

} // namespace bipedmc
