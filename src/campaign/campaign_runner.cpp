#include "campaign/campaign_runner.hpp"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "base/errors.hpp"
#include "campaign/campaign_block.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/file_verification.hpp"
#include "campaign/progress.hpp"
#include "campaign/status_counts.hpp"
#include "exec/thread_count.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

namespace {

void count_status(const std::vector<std::int64_t>& status, CampaignSummary& summary) {
  const StatusCounts c = StatusCounts::of(status);
  summary.counts = c.counts;
  summary.done = c.done;
}

/// campaign --resume of a file whose last write was cut short (issue #31): a kill while a chunk
/// was written leaves it failing its Fletcher-32 checksum, and verify refuses the file.  Those
/// rows were not finished (a status is written after its metrics, and a torn status chunk is no
/// status at all): when the torn chunks of the datasets a run writes are the file's only
/// damage, their rows are made pending again (in a copy renamed over the file) and computed anew
/// (deterministic: the resumed file is the uninterrupted one), with a one-line note naming them.
/// Any other damage is left to require_sound_file's refusal, the file untouched.
void recover_torn_chunks(const std::string& path) {
  if (!std::filesystem::exists(path)) return;
  const htri_t hdf5 = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (hdf5 <= 0) return;
  std::vector<std::pair<long, long>> torn;
  std::string first_finding;
  try {
    const FileVerification v = verify_file(path);
    if (v.sound() || v.kind != "campaign") return;
    first_finding = v.findings.front();
    torn = CampaignFile::torn_rows(path);
  } catch (const std::exception&) {
    return; // require_sound_file (or the open) says what is wrong
  }
  if (torn.empty()) return;
  CampaignFile::mark_pending(path, torn, [&](const std::string& copy) {
    const FileVerification again = verify_file(copy);
    if (!again.sound())
      throw InputError(path + " is damaged (bipedmc verify " + path + "): " + first_finding);
  });
  std::string rows;
  long count = 0;
  for (const auto& [first, last] : torn) {
    rows += (rows.empty() ? "" : ", ") + std::to_string(first) + ".." + std::to_string(last - 1);
    count += last - first;
  }
  std::cerr << "bipedmc: note: " << path << ": rows " << rows << " (" << count
            << " samples) failed their checksum (a write cut short): computed again\n";
}

} // namespace

long CampaignSummary::failed() const {
  return done - counts[static_cast<size_t>(SimStatus::kOk)];
}

long campaign_samples(const CampaignStudy& study, const CampaignOptions& options) {
  if (options.samples > 0) return options.samples;
  if (study.campaign.target_epsilon > 0.0) {
    return required_samples(study.campaign.target_epsilon, study.campaign.target_delta);
  }
  return study.campaign.samples;
}

CampaignRun::CampaignRun(const CampaignStudy& study, const CampaignOptions& options)
    : study_(study), start_(std::chrono::steady_clock::now()) {
  n_ = campaign_samples(study, options);
  const std::uint64_t seed = options.seed_given ? options.seed : study.campaign.seed;
  try {
    sampler_ = std::make_unique<Sampler>(study.campaign.design, study.uncertainty, n_, seed);
  } catch (const std::invalid_argument& e) {
    // The sample count cannot be drawn (a Latin hypercube of more than 2^40 samples from
    // --samples): the user's input, named by the study as before.
    throw UsageError(study.source_path + ": " + e.what());
  }
  const CampaignIdentity id{study_hash(study.source_text), seed, to_string(study.campaign.design), n_};
  const std::string shard = options.shard_count > 1 ? std::to_string(options.shard_index) + "/" +
                                                          std::to_string(options.shard_count)
                                                    : "";
  if (options.resume) {
    recover_torn_chunks(options.out); // rows of a write cut short: pending again
    require_sound_file(options.out);  // bipedmc verify first: a damaged file is refused
  }
  file_ = std::make_unique<CampaignFile>(
      options.resume ? CampaignFile::open_for_resume(options.out, id, shard)
                     : CampaignFile::create(options.out, study, *sampler_, id, shard, options.force));
  threads_ = thread_count(options.threads, study.campaign.threads);
  block_ = study.campaign.block;
  const long blocks = (n_ + block_ - 1) / block_;
  status_ = file_->read_all_status();
  for (long b = options.shard_index; b < blocks; b += options.shard_count) {
    long pending_in_block = 0;
    for (long i = b * block_; i < std::min(n_, (b + 1) * block_); ++i)
      pending_in_block += status_[static_cast<size_t>(i)] == kStatusPending;
    if (pending_in_block > 0) blocks_.push_back(b);
    todo_ += pending_in_block;
  }
  summary_.samples = n_;
}

CampaignRun::~CampaignRun() = default;

std::vector<char> CampaignRun::pending(long b) const {
  const long first = b * block_, last = std::min(n_, (b + 1) * block_);
  std::vector<char> mask(static_cast<size_t>(last - first));
  for (long i = first; i < last; ++i)
    mask[static_cast<size_t>(i - first)] = status_[static_cast<size_t>(i)] == kStatusPending;
  return mask;
}

void CampaignRun::commit(const BlockResult& r) {
  file_->write_sample_runs(r.first, r.computed, r.rows, r.messages);
  for (size_t k = 0; k < r.computed.size(); ++k) {
    if (r.computed[k])
      status_[static_cast<size_t>(r.first) + k] = static_cast<std::int64_t>(r.rows[k].status);
  }
  summary_.computed += r.count();
}

CampaignSummary CampaignRun::finish(int signal) {
  summary_.signal = signal;
  summary_.interrupted = signal != 0;
  count_status(status_, summary_);
  file_->set_complete(summary_.done == n_);
  summary_.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return summary_;
}

CampaignSummary run_campaign(const CampaignStudy& study, const CampaignOptions& options) {
  StopSignalGuard signals; // before the file exists: a signal during its creation stops the run cleanly
  CampaignRun run(study, options);
  Progress progress(run.todo(), options.progress);
  long computed = 0, failed = 0;
  for (long b : run.blocks()) {
    if (stop_requested()) break;
    const BlockResult r = compute_block(study, run.sampler(), b * run.block_size(), run.pending(b),
                                        run.threads(), [&](long finished, long failed_in_block) {
                                          progress.update(computed + finished, failed + failed_in_block);
                                        });
    run.commit(r);
    computed += r.count();
    failed += r.failed();
    progress.update(computed, failed);
  }
  progress.finish(computed, failed);
  return run.finish(g_stop_signal.load());
}

} // namespace bipedmc
