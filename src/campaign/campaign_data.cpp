#include "campaign/campaign_data.hpp"

#include <algorithm>

#include "io/study_file.hpp"

namespace bipedmc {

bool CampaignData::current_layout() const {
  return metric_layout == bipedmc::metric_layout();
}

std::array<double, kNumSampled> CampaignData::sample(long i) const {
  std::array<double, kNumSampled> v{};
  std::copy(perturbation.begin() + i * kNumSampled, perturbation.begin() + (i + 1) * kNumSampled, v.begin());
  return v;
}

FactorValues CampaignData::factor_values(long i) const {
  FactorValues f = no_factors();
  const size_t nf = factor_ids.size();
  for (size_t j = 0; j < nf; ++j)
    f[static_cast<size_t>(factor_ids[j])] = factors[static_cast<size_t>(i) * nf + j];
  return f;
}

SampleMetrics CampaignData::sample_metrics(long i) const {
  SampleMetrics m;
  const std::int64_t s = status[static_cast<size_t>(i)];
  if (s >= 0 && s < kNumSimStatus) m.status = static_cast<SimStatus>(s);
  for (int k = 0; k < kNumMetrics; ++k)
    for (int c = 0; c < kMetrics[k].cols; ++c)
      m.at(static_cast<Metric>(k), c) = at(static_cast<Metric>(k), i, c);
  return m;
}

CampaignData load_campaign(const std::string& path) {
  CampaignData d;
  d.path = path;
  const CampaignFile f = CampaignFile::open_read(path);
  const H5Group root = f.file().root();
  d.metric_layout = root.has_attribute("metrics") ? root.read_string_attribute("metrics") : "";
  d.n = f.samples();
  d.id = f.identity();
  d.study_text = root.read_string_attribute("study_text");
  d.study_path = root.read_string_attribute("study_path");
  d.study = parse_study(d.study_text, d.study_path);
  d.status = f.read_all_status();
  d.perturbation = f.read_perturbations(0, d.n);
  d.messages = f.read_messages(0, d.n);
  for (const std::string& name : f.factor_names()) {
    int id = -1;
    for (int k = 0; k < kNumFactors; ++k)
      if (name == kFactorInfo[static_cast<size_t>(k)].name) id = k;
    if (id < 0) throw CampaignMismatch(path + ": unknown implementation factor '" + name + "'");
    d.factor_ids.push_back(id);
  }
  d.factors = f.read_factors(0, d.n);
  for (int m = 0; m < kNumMetrics; ++m) {
    // Only datasets of this version's shape (a file of an older layout may differ).
    const std::string name = std::string("metrics/") + kMetrics[m].name;
    if (!root.contains(name)) continue;
    const std::vector<hsize_t> shape = root.open_dataset(name).shape();
    const auto n = static_cast<hsize_t>(d.n), cols = static_cast<hsize_t>(kMetrics[m].cols);
    if (shape == (cols == 1 ? std::vector<hsize_t>{n} : std::vector<hsize_t>{n, cols}))
      d.metric[static_cast<size_t>(m)] = f.read_metric(kMetrics[m], 0, d.n);
  }
  if (f.has_worst_case()) d.worst_case = f.read_worst_case();
  d.counts = StatusCounts::of(d.status);
  for (long i = 0; i < d.n; ++i) {
    if (complete_trajectory(d.status[static_cast<size_t>(i)])) d.complete.push_back(i);
  }
  return d;
}

void require_current_layout(const CampaignData& d, const std::string& use) {
  if (d.current_layout()) return;
  throw CampaignMismatch(
      d.path + " was written by a bipedmc with another set of metrics (" +
      (d.metric_layout.empty() ? std::string("before the metric list was recorded") : d.metric_layout) +
      "): run the campaign again to " + use + " (compare still reads it)");
}

} // namespace bipedmc
