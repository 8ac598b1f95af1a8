#include "campaign/campaign_data.hpp"

#include <algorithm>
#include <limits>
#include <utility>

#include "io/study_file.hpp"

namespace bipedmc {

namespace {

/// The metrics a layout attribute names ("max_abs_e[3],mu_required,..."), with their columns.
std::vector<std::pair<std::string, int>> parse_layout(const std::string& layout) {
  std::vector<std::pair<std::string, int>> out;
  size_t start = 0;
  while (start < layout.size()) {
    size_t end = layout.find(',', start);
    if (end == std::string::npos) end = layout.size();
    const std::string item = layout.substr(start, end - start);
    const size_t bracket = item.find('[');
    int cols = 1;
    if (bracket != std::string::npos) {
      cols = 0;
      for (size_t k = bracket + 1; k < item.size() && item[k] != ']'; ++k)
        cols = item[k] >= '0' && item[k] <= '9' && cols < 1000 ? 10 * cols + (item[k] - '0') : -1;
    }
    out.emplace_back(item.substr(0, bracket), cols);
    start = end + 1;
  }
  return out;
}

} // namespace

bool CampaignData::current_layout() const {
  return metric_layout == bipedmc::metric_layout();
}

bool CampaignData::compatible_layout() const {
  if (current_layout()) return true;
  if (metric_layout.empty()) return false; // before the list was recorded: unknown shapes
  for (const auto& [name, cols] : parse_layout(metric_layout))
    for (const MetricInfo& m : kMetrics)
      if (name == m.name && cols != m.cols) return false;
  return true;
}

std::string CampaignData::missing_metric_names() const {
  std::string out;
  for (Metric m : missing_metrics)
    out += (out.empty() ? "" : ", ") + std::string(kMetrics[m].name);
  return out;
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

namespace {

/// Everything but the per-sample arrays (the counts left to the caller).
CampaignData read_header(const CampaignFile& f, const std::string& path) {
  CampaignData d;
  d.path = path;
  const H5Group root = f.file().root();
  d.metric_layout = root.has_attribute("metrics") ? root.read_string_attribute("metrics") : "";
  for (int m = 0; m < kNumMetrics; ++m)
    if (!root.contains(std::string("metrics/") + kMetrics[m].name)) d.missing_metrics.push_back(Metric(m));
  d.n = f.samples();
  d.id = f.identity();
  d.study_text = root.read_string_attribute("study_text");
  d.study_path = root.read_string_attribute("study_path");
  d.study = parse_study(d.study_text, d.study_path);
  for (const std::string& name : f.factor_names()) {
    int id = -1;
    for (int k = 0; k < kNumFactors; ++k)
      if (name == kFactorInfo[static_cast<size_t>(k)].name) id = k;
    if (id < 0) throw CampaignMismatch(path + ": unknown implementation factor '" + name + "'");
    d.factor_ids.push_back(id);
  }
  if (f.has_worst_case()) d.worst_case = f.read_worst_case();
  return d;
}

/// Rows [first, first + count) of metric m of f (d: its header), checked: NaN in every row for
/// a metric newer than the file.
std::vector<double> read_metric_rows(const CampaignFile& f, const CampaignData& d, int m, long first,
                                     long count) {
  const H5Group root = f.file().root();
  const std::string name = std::string("metrics/") + kMetrics[m].name;
  const auto cols = static_cast<hsize_t>(kMetrics[m].cols);
  if (!root.contains(name)) {
    // A metric newer than the file: NaN in every row (missing_metrics says so), so that every
    // reader indexes a full row and none reads a value that was never computed.
    return std::vector<double>(static_cast<size_t>(count) * cols, std::numeric_limits<double>::quiet_NaN());
  }
  // A dataset of another shape is a damaged or foreign file (a file is untrusted input).
  const std::vector<hsize_t> shape = root.open_dataset(name).shape();
  const auto n = static_cast<hsize_t>(d.n);
  if (shape != (cols == 1 ? std::vector<hsize_t>{n} : std::vector<hsize_t>{n, cols})) {
    std::string dims;
    for (hsize_t x : shape)
      dims += (dims.empty() ? "" : " x ") + std::to_string(x);
    throw CampaignMismatch(d.path + ": /" + name + " is " + (dims.empty() ? "a scalar" : dims) + ", not " +
                           std::to_string(n) + (cols == 1 ? "" : " x " + std::to_string(cols)) +
                           " (N samples x the metric's columns): a damaged file?");
  }
  return f.read_metric(kMetrics[m], first, count);
}

/// Fills d's per-sample arrays with rows [first, first + count) of f.
void read_rows(const CampaignFile& f, CampaignData& d, long first, long count) {
  d.first = first;
  d.status = f.read_status(first, count); // checked on read (CampaignFile::read_status)
  d.perturbation = f.read_perturbations(first, count);
  d.messages = f.read_messages(first, count);
  d.factors = f.read_factors(first, count);
  for (int m = 0; m < kNumMetrics; ++m) {
    std::vector<double>& values = d.metric[static_cast<size_t>(m)];
    values.clear();
    values = read_metric_rows(f, d, m, first, count);
  }
  d.index_rows();
}

} // namespace

CampaignData load_campaign(const std::string& path) {
  const CampaignFile f = CampaignFile::open_read(path);
  CampaignData d = read_header(f, path);
  read_rows(f, d, 0, d.n);
  d.counts = StatusCounts::of(d.status);
  return d;
}

CampaignData load_campaign_header(const std::string& path) {
  const CampaignFile f = CampaignFile::open_read(path);
  CampaignData d = read_header(f, path);
  for (long first = 0; first < d.n; first += kSampleBlockRows)
    d.counts.add(f.read_status(first, std::min(kSampleBlockRows, d.n - first)));
  return d;
}

void for_each_sample_block(const CampaignData& d, const std::function<void(const CampaignData&)>& visit,
                           long rows) {
  if (d.first == 0 && d.rows() == d.n) {
    visit(d);
    return;
  }
  rows = std::max(rows, 1L);
  const CampaignFile f = CampaignFile::open_read(d.path);
  CampaignData block = d;
  for (long first = 0; first < d.n; first += rows) {
    read_rows(f, block, first, std::min(rows, d.n - first));
    visit(block);
  }
}

std::vector<std::int64_t> read_status_column(const CampaignData& header) {
  return CampaignFile::open_read(header.path).read_all_status();
}

std::vector<double> read_metric_column(const CampaignData& header, Metric m) {
  const CampaignFile f = CampaignFile::open_read(header.path);
  return read_metric_rows(f, header, m, 0, header.n);
}

std::vector<double> read_coordinate_column(const CampaignData& header, int c) {
  const CampaignFile f = CampaignFile::open_read(header.path);
  std::vector<double> out;
  out.reserve(static_cast<size_t>(header.n));
  const size_t nf = header.factor_ids.size();
  const auto j =
      static_cast<size_t>(std::find(header.factor_ids.begin(), header.factor_ids.end(), c - kNumSampled) -
                          header.factor_ids.begin());
  for (long first = 0; first < header.n; first += kSampleBlockRows) {
    const long count = std::min(kSampleBlockRows, header.n - first);
    const std::vector<double> block =
        c < kNumSampled ? f.read_perturbations(first, count) : f.read_factors(first, count);
    const size_t stride = c < kNumSampled ? kNumSampled : nf;
    const size_t col = c < kNumSampled ? static_cast<size_t>(c) : j;
    for (long k = 0; k < count; ++k)
      out.push_back(block[static_cast<size_t>(k) * stride + col]);
  }
  return out;
}

std::vector<double> read_samples(const CampaignData& header, long first, long count) {
  return CampaignFile::open_read(header.path).read_perturbations(first, count);
}

std::array<double, kNumSampled> read_sample(const CampaignData& header, long i) {
  const std::vector<double> row = CampaignFile::open_read(header.path).read_perturbations(i, 1);
  std::array<double, kNumSampled> v{};
  std::copy(row.begin(), row.begin() + kNumSampled, v.begin());
  return v;
}

std::string read_message(const CampaignData& header, long i) {
  return CampaignFile::open_read(header.path).read_messages(i, 1).front();
}

void CampaignData::index_rows() {
  ok_rows.clear();
  failed_rows.clear();
  for (long i = 0; i < rows(); ++i) {
    const std::optional<SimStatus> s = status_of(status[static_cast<size_t>(i)]);
    if (!s) continue; // pending
    if (*s == SimStatus::kOk)
      ok_rows.push_back(i);
    else if (is_closed_loop_failure(*s))
      failed_rows.push_back(i);
  }
}

void require_current_layout(const CampaignData& d, const std::string& use) {
  if (d.compatible_layout()) return;
  throw CampaignMismatch(
      d.path + " was written by a bipedmc with another set of metrics (" +
      (d.metric_layout.empty() ? std::string("before the metric list was recorded") : d.metric_layout) +
      "): run the campaign again to " + use + " (compare still reads it)");
}

} // namespace bipedmc
