// HDF5 store of a campaign (layout in src/campaign/README.md, "Campaign file").
//
// Every dataset has its final shape from the start (N rows, contiguous, allocated and
// filled when the file is created), so writing finished samples changes raw data only,
// never metadata: a process killed at any moment leaves a readable file.  Rows are
// committed in two flushed steps, metrics first and status last, so a sample whose status
// is not "pending" always has its metrics on disk.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/errors.hpp"
#include "campaign/sample_metrics.hpp"
#include "campaign/worst_case_result.hpp"
#include "config/campaign_study.hpp"
#include "exec/build_info.hpp"
#include "io/hdf5_file.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// Status code of a sample not computed yet.
inline constexpr std::int64_t kStatusPending = -1;
/// Width of the per-sample failure message [bytes].
inline constexpr std::size_t kMessageWidth = 160;

/// Identity of a campaign: what must match for a resume or a merge.
struct CampaignIdentity {
  std::string study_hash; ///< FNV-1a 64 of the study text, hex
  std::uint64_t seed = 0;
  std::string design;
  long samples = 0;
  /// Instruction set of the build that computes the samples (root attribute isa; "generic" for
  /// a file written before it was recorded): another one changes results at rounding level.
  std::string isa = kBuildIsa;
};

/// FNV-1a 64-bit hash of a text, as 16 hex digits.
std::string study_hash(const std::string& text);

/// The metric datasets this version writes, "name[cols],..." in kMetrics order; stored as the
/// root attribute "metrics" so that a resume refuses a file of another layout.
std::string metric_layout();

/// A file operation the campaign store refuses: replacing a file without --force, resuming a
/// file that does not exist.  Nothing was touched.
class CampaignRefused : public RefusalError {
public:
  using RefusalError::RefusalError;
};

/// Thrown when a file does not belong to the campaign at hand (resume, merge).
class CampaignMismatch : public CampaignRefused {
public:
  using CampaignRefused::CampaignRefused;
};

class CampaignFile {
public:
  /// Creates `path` with the study, the identity and every sample's perturbation.  Refuses
  /// (CampaignRefused) when the file exists and `overwrite` is false.
  static CampaignFile create(const std::string& path, const CampaignStudy& study, const Sampler& sampler,
                             const CampaignIdentity& id, const std::string& shard, bool overwrite);
  /// Opens an existing campaign for writing; CampaignMismatch when its identity (the instruction
  /// set included), its metric layout or its shard ("k/K", "" for a whole campaign) differs.
  static CampaignFile open_for_resume(const std::string& path, const CampaignIdentity& id,
                                      const std::string& shard);
  /// Opens read-only.
  static CampaignFile open_read(const std::string& path);

  CampaignIdentity identity() const;
  long samples() const { return n_; }
  const std::string& path() const { return path_; }
  H5File& file() { return file_; }
  const H5File& file() const { return file_; }

  /// Rows [first, first + count) of /samples/status; throws CampaignMismatch (naming the file,
  /// the dataset and the sample) for a code that is neither -1 nor a status (a damaged file).
  std::vector<std::int64_t> read_status(long first, long count) const;
  std::vector<std::int64_t> read_all_status() const { return read_status(0, n_); }
  /// Rows [first, first + count) of /metrics/<name> as a row-major buffer.
  std::vector<double> read_metric(const MetricInfo& m, long first, long count) const;
  std::vector<double> read_perturbations(long first, long count) const; ///< count x 26
  std::vector<std::string> read_messages(long first, long count) const;
  /// Names of the stored implementation factors (/samples/implementation_factors columns), in
  /// factor order; empty when the campaign varies none.
  std::vector<std::string> factor_names() const;
  /// Rows [first, first + count) of /samples/implementation_factors, count x factor_names().size().
  std::vector<double> read_factors(long first, long count) const;

  /// Commits finished samples first..first+rows.size()-1 (consecutive): metrics, flush,
  /// status and messages, flush.
  void write_samples(long first, const std::vector<SampleMetrics>& rows,
                     const std::vector<std::string>& messages);
  /// Commits the entries k of rows/messages with done[k] (sample first + k), one
  /// write_samples call per run of consecutive done entries.
  void write_sample_runs(long first, const std::vector<char>& done, const std::vector<SampleMetrics>& rows,
                         const std::vector<std::string>& messages);
  /// Marks the file complete (every sample done) or not; flushes.
  void set_complete(bool complete);

  /// True when the file holds a worst-case search (/worst_case).
  bool has_worst_case() const;
  /// The stored worst-case search; throws when there is none (has_worst_case).
  WorstCaseSearch read_worst_case() const;
  /// Stores `search` as /worst_case in the closed campaign file `path` without ever leaving
  /// a half-written file there: the group is written into a copy (`path`.worst_case.tmp),
  /// flushed and closed, and the copy renamed over `path`.  Killed at any moment, `path` is
  /// the file before or the file after; the samples are never touched.  Replaces a stored
  /// search.
  static void store_worst_case(const std::string& path, const WorstCaseSearch& search);

  /// True when the file holds the group `name` (e.g. "requirements").
  bool has_group(const std::string& name) const;
  /// Stores the group `name`, written by `write(root)`, in the closed campaign file `path`, as
  /// store_worst_case does: the file before or the file after, the samples never touched; a
  /// stored group of that name is replaced.  What the layers above keep beside the samples
  /// (the pipeline's /requirements, app/campaign_pipeline.hpp) is stored through here.
  static void store_group(const std::string& path, const std::string& name,
                          const std::function<void(H5Group& root)>& write);

  /// Rows [first, last) of the chunks of the datasets a run writes (statuses, messages, metrics)
  /// that fail their Fletcher-32 checksum in the closed campaign file `path`: a chunk torn by a
  /// process killed while writing it (issue #31).  Empty for a file without checksums.
  static std::vector<std::pair<long, long>> torn_rows(const std::string& path);
  /// Makes `rows` of the closed campaign file `path` pending again (status -1, metrics NaN,
  /// message empty: the values a new file holds), whatever their chunks' checksums, as
  /// store_group does (a copy renamed over `path`; `accept(copy)` runs on the closed copy before
  /// the rename and may throw to keep `path` as it was).  Give whole chunks (torn_rows).
  static void mark_pending(const std::string& path, const std::vector<std::pair<long, long>>& rows,
                           const std::function<void(const std::string& copy)>& accept);

private:
  CampaignFile(H5File file, std::string path, long n)
      : file_(std::move(file)), path_(std::move(path)), n_(n) {}
  H5File file_;
  std::string path_;
  long n_;
};

} // namespace bipedmc
