// A campaign file read into memory, typed: the one reader of campaign files for `report`,
// `compare` and the worst-case search phase (src/campaign/README.md, "Campaign file").
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "campaign/status_counts.hpp"
#include "campaign/worst_case_result.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

struct CampaignData {
  std::string path;          ///< as given to load_campaign
  CampaignIdentity id;       ///< study hash, seed, design, N
  std::string metric_layout; ///< root attribute "metrics" ("" when the file predates it)
  std::string study_text;    ///< the study the campaign ran, verbatim
  std::string study_path;
  /// study_text parsed: the single source of every study value the analysis uses (mu_limit,
  /// the uncertainty box, the gains, the search's starts and budget).
  CampaignStudy study;
  long n = 0;
  std::vector<std::int64_t> status;  ///< N codes, -1 pending
  std::vector<std::string> messages; ///< N failure reasons
  std::vector<double> perturbation;  ///< N x kNumSampled, row major
  /// Varied implementation factors (ImplementationFactor order) and their values, N x F row
  /// major (/samples/implementation_factors; empty when the campaign varies none).
  std::vector<int> factor_ids;
  std::vector<double> factors;
  std::array<std::vector<double>, kNumMetrics> metric; ///< N x cols each; empty if not in the file
  std::optional<WorstCaseSearch> worst_case;           ///< /worst_case, when stored
  StatusCounts counts;                                 ///< of `status`
  std::vector<long> complete;                          ///< samples with a complete trajectory, increasing

  /// True when the file holds this version's metric datasets (report and search need them).
  bool current_layout() const;
  double mu_limit() const { return study.campaign.mu_limit; }
  double at(Metric m, long i, int col = 0) const {
    return metric[m][static_cast<size_t>(i * kMetrics[m].cols + col)];
  }
  /// Row i of metric m (kMetrics[m].cols values).
  const double* row(Metric m, long i) const { return &metric[m][static_cast<size_t>(i * kMetrics[m].cols)]; }
  std::array<double, kNumSampled> sample(long i) const;
  /// The implementation factors of sample i (NaN for those not varied).
  FactorValues factor_values(long i) const;
  /// Every metric of sample i (status from the file; pending reads as ok).
  SampleMetrics sample_metrics(long i) const;
};

/// Reads a campaign file: identity, study, every sample's status, message, sampled values and
/// metrics, and the stored worst-case search.  Metric datasets the file lacks stay empty.
/// Throws CampaignMismatch for a file that is not a campaign, StudyError when the stored study
/// does not parse, std::runtime_error for HDF5 errors.
CampaignData load_campaign(const std::string& path);

/// Throws CampaignMismatch unless `d` has this version's metric layout; `use` says what needs
/// it ("report on it").
void require_current_layout(const CampaignData& d, const std::string& use);

} // namespace bipedmc
