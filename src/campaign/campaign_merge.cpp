#include "campaign/campaign_merge.hpp"

#include <cstring>

#include "base/errors.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/file_verification.hpp"
#include "io/study_file.hpp"

namespace bipedmc {

namespace {

/// Rows [first, first + count) of one input, as the campaign file stores them.
struct Rows {
  std::vector<std::int64_t> status;
  std::vector<SampleMetrics> metrics;
  std::vector<std::string> messages;
};

Rows read_rows(const CampaignFile& f, long first, long count) {
  Rows r;
  r.status = f.read_status(first, count);
  r.messages = f.read_messages(first, count);
  r.metrics.resize(static_cast<size_t>(count));
  for (const MetricInfo& m : kMetrics) {
    const std::vector<double> v = f.read_metric(m, first, count);
    for (long i = 0; i < count; ++i) {
      for (int c = 0; c < m.cols; ++c) {
        r.metrics[static_cast<size_t>(i)].values[static_cast<size_t>(m.offset + c)] =
            v[static_cast<size_t>(i * m.cols + c)];
      }
    }
  }
  for (long i = 0; i < count; ++i) {
    const std::int64_t s = r.status[static_cast<size_t>(i)];
    if (s != kStatusPending) r.metrics[static_cast<size_t>(i)].status = static_cast<SimStatus>(s);
  }
  return r;
}

bool same_row(const SampleMetrics& a, const SampleMetrics& b) {
  // Bitwise, except the wall time, which is a measurement.
  for (int k = 0; k < kNumMetricValues; ++k) {
    if (k == kMetrics[kWallTime].offset) continue;
    if (std::memcmp(&a.values[static_cast<size_t>(k)], &b.values[static_cast<size_t>(k)], sizeof(double)) !=
        0)
      return false;
  }
  return a.status == b.status;
}

} // namespace

MergeSummary merge_campaigns(const std::string& out, const std::vector<std::string>& inputs, bool force) {
  if (inputs.empty()) throw UsageError("merge needs at least one input file");
  std::vector<CampaignFile> files;
  for (const std::string& in : inputs) {
    require_sound_file(in); // checksums and consistency first (bipedmc verify): a damaged shard is refused
    try {
      files.push_back(CampaignFile::open_read(in));
    } catch (const CampaignRefused&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError(e.what()); // an input that cannot be read: the user's, not an output failure
    }
  }
  const CampaignIdentity id = files.front().identity();
  for (size_t k = 1; k < files.size(); ++k) {
    const CampaignIdentity other = files[k].identity();
    if (other.study_hash != id.study_hash || other.seed != id.seed || other.design != id.design ||
        other.samples != id.samples) {
      throw CampaignMismatch(inputs[k] + " and " + inputs.front() + " are not shards of the same campaign");
    }
    if (other.isa != id.isa) {
      throw CampaignMismatch(inputs[k] + " and " + inputs.front() +
                             " were computed by builds for different instruction sets (root attribute isa: " +
                             other.isa + " in " + inputs[k] + ", " + id.isa + " in " + inputs.front() +
                             "): their samples are not bit-identical; merge shards of one build");
    }
  }
  // The merged file records the shards' instruction set (id.isa), whatever this build's: the
  // merge computes nothing, and a resume of the merged file needs a build of theirs.
  H5Group root = files.front().file().root();
  const CampaignStudy study =
      parse_study(root.read_string_attribute("study_text"), root.read_string_attribute("study_path"));
  CampaignStudy with_path = study;
  with_path.source_path = root.read_string_attribute("study_path");
  const Sampler sampler(study.campaign.design, study.uncertainty, id.samples, id.seed);
  CampaignFile merged = CampaignFile::create(out, with_path, sampler, id, "", force);

  MergeSummary summary;
  summary.samples = id.samples;
  const long block = study.campaign.block;
  for (long first = 0; first < id.samples; first += block) {
    const long count = std::min(block, id.samples - first);
    std::vector<Rows> parts;
    for (const CampaignFile& f : files)
      parts.push_back(read_rows(f, first, count));
    Rows out;
    out.metrics.resize(static_cast<size_t>(count));
    out.messages.resize(static_cast<size_t>(count));
    std::vector<char> done(static_cast<size_t>(count), 0);
    for (long i = 0; i < count; ++i) {
      const auto row = static_cast<size_t>(i);
      for (size_t k = 0; k < parts.size(); ++k) {
        if (parts[k].status[row] == kStatusPending) continue;
        if (done[row] && !same_row(out.metrics[row], parts[k].metrics[row])) {
          throw CampaignMismatch("sample " + std::to_string(first + i) + " differs between the inputs (" +
                                 inputs[k] + ")");
        }
        out.metrics[row] = parts[k].metrics[row];
        out.messages[row] = parts[k].messages[row];
        done[row] = 1;
      }
      summary.done += done[row];
    }
    merged.write_sample_runs(first, done, out.metrics, out.messages);
  }
  merged.set_complete(summary.done == id.samples);
  return summary;
}

} // namespace bipedmc
