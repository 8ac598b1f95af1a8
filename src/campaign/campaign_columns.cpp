#include "campaign/campaign_columns.hpp"

#include <algorithm>

namespace bipedmc {

CampaignColumns::CampaignColumns(const CampaignData& d) : d_(d), in_memory_(d.first == 0 && d.rows() == d.n) {
  if (in_memory_) {
    index_.status = d.status;
    index_.ok_rows = d.ok_rows;
    index_.failed_rows = d.failed_rows;
  } else {
    index_.status = read_status_column(d);
    index_.index_rows();
  }
}

const std::vector<double>& CampaignColumns::metric(Metric m) const {
  if (in_memory_) return d_.metric[static_cast<size_t>(m)];
  if (held_ != static_cast<int>(m)) {
    metric_.clear();
    metric_.shrink_to_fit(); // the previous metric freed before the next is read
    metric_ = read_metric_column(d_, m);
    held_ = static_cast<int>(m);
  }
  return metric_;
}

std::vector<double> CampaignColumns::coordinate(int c) const {
  if (!in_memory_) return read_coordinate_column(d_, c);
  std::vector<double> out(static_cast<size_t>(d_.n));
  const size_t nf = d_.factor_ids.size();
  const auto j = static_cast<size_t>(std::find(d_.factor_ids.begin(), d_.factor_ids.end(), c - kNumSampled) -
                                     d_.factor_ids.begin());
  for (long i = 0; i < d_.n; ++i)
    out[static_cast<size_t>(i)] = c < kNumSampled ? d_.perturbation[static_cast<size_t>(i * kNumSampled + c)]
                                                  : d_.factors[static_cast<size_t>(i) * nf + j];
  return out;
}

std::vector<double> CampaignColumns::samples(long first, long count) const {
  if (!in_memory_) return read_samples(d_, first, count);
  return std::vector<double>(d_.perturbation.begin() + first * kNumSampled,
                             d_.perturbation.begin() + (first + count) * kNumSampled);
}

std::array<double, kNumSampled> CampaignColumns::sample(long i) const {
  return in_memory_ ? d_.sample(i) : read_sample(d_, i);
}

std::string CampaignColumns::message(long i) const {
  return in_memory_ ? d_.messages[static_cast<size_t>(i)] : read_message(d_, i);
}

} // namespace bipedmc
