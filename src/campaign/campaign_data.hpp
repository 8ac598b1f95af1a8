// A campaign file read into memory, typed: the one reader of campaign files for `report`,
// `compare` and the worst-case search phase (src/campaign/README.md, "Campaign file").
#pragma once

#include <array>
#include <cstdint>
#include <functional>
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

/// A campaign file read into memory: the whole file (load_campaign) or its header alone
/// (load_campaign_header: every per-sample array empty) or a header with one block of rows
/// (for_each_sample_block).  Row k of the per-sample arrays is sample first + k.
struct CampaignData {
  std::string path;          ///< as given to load_campaign
  CampaignIdentity id;       ///< study hash, seed, design, N
  std::string metric_layout; ///< root attribute "metrics" ("" when the file predates it)
  std::string study_text;    ///< the study the campaign ran, verbatim
  std::string study_path;
  /// study_text parsed: the single source of every study value the analysis uses (mu_limit,
  /// the uncertainty box, the gains, the search's starts and budget).
  CampaignStudy study;
  long n = 0;                        ///< samples of the campaign
  long first = 0;                    ///< sample index of row 0 of the per-sample arrays
  std::vector<std::int64_t> status;  ///< one code per row, -1 pending
  std::vector<std::string> messages; ///< one failure reason per row
  std::vector<double> perturbation;  ///< rows x kNumSampled, row major
  /// Varied implementation factors (ImplementationFactor order) and their values, rows x F
  /// row major (/samples/implementation_factors; empty when the campaign varies none).
  std::vector<int> factor_ids;
  std::vector<double> factors;
  std::array<std::vector<double>, kNumMetrics> metric; ///< rows x cols each; empty if not in the file
  std::optional<WorstCaseSearch> worst_case;           ///< /worst_case, when stored
  StatusCounts counts;                                 ///< of every sample's status (the header's too)
  /// Rows that ended ok: exact values of every metric, increasing (index_rows).
  std::vector<long> ok_rows;
  /// Rows that failed in closed loop (is_closed_loop_failure), increasing: censored observations,
  /// which the statistics rank beyond every value of the ok rows (src/campaign/README.md,
  /// "Failures").  Design failures (no controller) are in neither list.
  std::vector<long> failed_rows;

  /// Fills ok_rows and failed_rows from `status`.
  void index_rows();

  /// Rows held in the per-sample arrays (n after load_campaign, 0 in a header).
  long rows() const { return static_cast<long>(status.size()); }

  /// Metrics of this version the file does not hold (written by an older bipedmc): their
  /// per-sample arrays read NaN for every row, and the analysis says they are missing.
  std::vector<Metric> missing_metrics;

  /// True when the file holds this version's metric datasets, every one (current) or all but
  /// newer ones (compatible: each metric it names has this version's columns).  Report, search
  /// and requirements need a compatible layout; a missing metric is said, never a refusal.
  bool current_layout() const;
  bool compatible_layout() const;
  /// "chatter_frequency, torque_limit_active", or "" when none is missing.
  std::string missing_metric_names() const;
  double mu_limit() const { return study.campaign.mu_limit; }
  double at(Metric m, long i, int col = 0) const {
    return metric[m][static_cast<size_t>(i * kMetrics[m].cols + col)];
  }
  /// Row i of metric m (kMetrics[m].cols values).  Here and below i is a row (sample first + i).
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
/// does not parse, std::runtime_error for HDF5 errors.  Memory grows with N (about 1 kB a
/// sample): what visits every sample once reads the header and streams the rows instead, and the
/// report reads the header's columns one at a time (campaign_columns.hpp).
CampaignData load_campaign(const std::string& path);

/// The header of a campaign file: what load_campaign reads except the per-sample arrays (the
/// status counts are counted block by block); memory does not depend on N.  Throws as
/// load_campaign does.
CampaignData load_campaign_header(const std::string& path);

/// Rows per block of for_each_sample_block (about 10 MB of metrics).
inline constexpr long kSampleBlockRows = 8192;

/// Calls visit(block) for consecutive blocks of samples, in index order, covering [0, n): `d`
/// itself when it holds every row (load_campaign), else blocks of at most `rows` samples read
/// from d.path (d a header), each a copy of the header with its rows, so that memory does not
/// grow with N.  Throws as load_campaign does.
void for_each_sample_block(const CampaignData& d, const std::function<void(const CampaignData&)>& visit,
                           long rows = kSampleBlockRows);

/// Columns of a campaign file read one at a time from header.path (`header` from
/// load_campaign_header), so that an analysis that visits one column after another holds one
/// column, not the whole file (campaign_columns.hpp).  Each is checked as load_campaign checks
/// it and throws as it does.  Every sample's status:
std::vector<std::int64_t> read_status_column(const CampaignData& header);
/// Metric m of every sample, n x cols row major (NaN in every row for a metric the file lacks).
std::vector<double> read_metric_column(const CampaignData& header, Metric m);
/// Coordinate c of every sample (coordinate_name: a sampled coordinate c < kNumSampled, else the
/// implementation factor c - kNumSampled, which the file must hold), read block by block.
std::vector<double> read_coordinate_column(const CampaignData& header, int c);
/// The sampled values of samples [first, first + count), count x kNumSampled row major.
std::vector<double> read_samples(const CampaignData& header, long first, long count);
/// Sample i's sampled values, and its failure message.
std::array<double, kNumSampled> read_sample(const CampaignData& header, long i);
std::string read_message(const CampaignData& header, long i);

/// Throws CampaignMismatch unless `d` has a compatible metric layout (compatible_layout: this
/// version's, or an older one that lacks newer metrics); `use` says what needs it ("report on it").
void require_current_layout(const CampaignData& d, const std::string& use);

} // namespace bipedmc
