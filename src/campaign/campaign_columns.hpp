// The per-sample arrays of a campaign one column at a time (issue #33, item 5): from a loaded
// campaign (load_campaign: the columns are its arrays, nothing is copied) or streamed from the
// file of a header (load_campaign_header: each column read when asked, the previous metric
// freed), so that an analysis visiting one column after another holds one column, not the whole
// file.  Both give the same values, so that the analysis is one code for both.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/campaign_data.hpp"

namespace bipedmc {

class CampaignColumns {
public:
  /// `d` a loaded campaign (every row) or a header (no row: the columns are read from d.path).
  /// Reads every sample's status at once (streamed) and indexes the rows.  `d` must outlive this.
  explicit CampaignColumns(const CampaignData& d);

  /// The campaign: what for_each_sample_block and evaluate_requirements take (they stream a header).
  const CampaignData& data() const { return d_; }
  /// True when `d` holds every row (nothing is read from the file).
  bool in_memory() const { return in_memory_; }

  /// Every sample's status (-1 pending), and the rows that ended ok and failed in closed loop
  /// (CampaignData::index_rows).
  const std::vector<std::int64_t>& status() const { return index_.status; }
  const std::vector<long>& ok_rows() const { return index_.ok_rows; }
  const std::vector<long>& failed_rows() const { return index_.failed_rows; }

  /// Metric m of every sample, n x cols row major.  Streamed, it is read when asked and held
  /// until another metric is asked: the reference is valid until the next call.
  const std::vector<double>& metric(Metric m) const;
  /// Coordinate c of every sample (coordinate_name), a copy.
  std::vector<double> coordinate(int c) const;
  /// The sampled values of samples [first, first + count), count x kNumSampled row major.
  std::vector<double> samples(long first, long count) const;
  /// Sample i's sampled values and failure message.
  std::array<double, kNumSampled> sample(long i) const;
  std::string message(long i) const;

private:
  const CampaignData& d_;
  bool in_memory_;
  CampaignData index_; ///< status, ok_rows and failed_rows of every sample (streamed; else d's)
  mutable int held_ = -1;
  mutable std::vector<double> metric_;
};

} // namespace bipedmc
