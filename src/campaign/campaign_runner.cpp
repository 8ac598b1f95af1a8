#include "campaign/campaign_runner.hpp"

#include <omp.h>

#include <chrono>
#include <csignal>

#include "campaign/campaign_file.hpp"
#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/sampling.hpp"

namespace bipedmc {

std::atomic<int> g_stop_signal{0};

namespace {

extern "C" void on_stop_signal(int sig) {
  g_stop_signal.store(sig);
}

/// Installs the SIGINT/SIGTERM handlers for the lifetime of a run.
struct SignalGuard {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  SignalGuard() {
    g_stop_signal.store(0);
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~SignalGuard() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

void count_status(const std::vector<std::int64_t>& status, CampaignSummary& summary) {
  summary.counts.fill(0);
  summary.done = 0;
  for (std::int64_t s : status) {
    if (s == kStatusPending) continue;
    ++summary.done;
    if (s >= 0 && s < kNumSimStatus) ++summary.counts[static_cast<size_t>(s)];
  }
}

} // namespace

long CampaignSummary::failed() const {
  return done - counts[static_cast<size_t>(SimStatus::kOk)];
}

long campaign_samples(const StudyConfig& study, const CampaignOptions& options) {
  if (options.samples > 0) return options.samples;
  if (study.campaign.target_epsilon > 0.0) {
    return required_samples(study.campaign.target_epsilon, study.campaign.target_delta);
  }
  return study.campaign.samples;
}

CampaignSummary run_campaign(const StudyConfig& study, const CampaignOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const long n = campaign_samples(study, options);
  const std::uint64_t seed = options.seed_given ? options.seed : study.campaign.seed;
  const Sampler sampler(study.campaign.design, study.uncertainty, n, seed);
  const CampaignIdentity id{study_hash(study.source_text), seed, to_string(study.campaign.design), n};
  const std::string shard = options.shard_count > 1 ? std::to_string(options.shard_index) + "/" +
                                                          std::to_string(options.shard_count)
                                                    : "";

  SignalGuard signals; // before the file exists: a signal during its creation stops the run cleanly
  CampaignFile file = options.resume
                          ? CampaignFile::open_for_resume(options.out, id)
                          : CampaignFile::create(options.out, study, sampler, id, shard, options.force);
  const int threads = options.threads > 0          ? options.threads
                      : study.campaign.threads > 0 ? study.campaign.threads
                                                   : omp_get_max_threads();
  const long block = study.campaign.block;
  const long blocks = (n + block - 1) / block;

  // What this run must compute: pending samples of this shard's blocks.
  std::vector<std::int64_t> status = file.read_all_status();
  long todo = 0;
  for (long b = options.shard_index; b < blocks; b += options.shard_count) {
    for (long i = b * block; i < std::min(n, (b + 1) * block); ++i)
      todo += status[static_cast<size_t>(i)] == kStatusPending;
  }

  CampaignSummary summary;
  summary.samples = n;
  Progress progress(todo, options.progress);
  std::vector<SampleMetrics> rows(static_cast<size_t>(block));
  std::vector<std::string> messages(static_cast<size_t>(block));
  std::vector<long> pending;
  long failed_now = 0;

  for (long b = options.shard_index; b < blocks; b += options.shard_count) {
    if (g_stop_signal.load() != 0) break;
    const long first = b * block, last = std::min(n, (b + 1) * block);
    pending.clear();
    for (long i = first; i < last; ++i) {
      if (status[static_cast<size_t>(i)] == kStatusPending) pending.push_back(i);
    }
    if (pending.empty()) continue;
    const long np = static_cast<long>(pending.size());
    std::atomic<long> finished{0}, failed_in_block{0};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long k = 0; k < np; ++k) {
      const long i = pending[static_cast<size_t>(k)];
      SampleMetrics& row = rows[static_cast<size_t>(i - first)];
      row = evaluate_sample(study, sampler.sample(i), messages[static_cast<size_t>(i - first)]);
      failed_in_block += row.status != SimStatus::kOk;
      ++finished;
      // Only the first thread touches the progress output (it is not thread safe).
      if (omp_get_thread_num() == 0)
        progress.update(summary.computed + finished, failed_now + failed_in_block);
    }
    std::vector<char> computed(static_cast<size_t>(last - first), 0);
    for (long i : pending)
      computed[static_cast<size_t>(i - first)] = 1;
    rows.resize(computed.size());
    messages.resize(computed.size());
    file.write_sample_runs(first, computed, rows, messages);
    for (long i : pending) {
      status[static_cast<size_t>(i)] = static_cast<std::int64_t>(rows[static_cast<size_t>(i - first)].status);
      failed_now += rows[static_cast<size_t>(i - first)].status != SimStatus::kOk;
    }
    summary.computed += np;
    progress.update(summary.computed, failed_now);
  }
  progress.finish(summary.computed, failed_now);

  summary.signal = g_stop_signal.load();
  summary.interrupted = summary.signal != 0;
  count_status(status, summary);
  file.set_complete(summary.done == n);
  summary.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

} // namespace bipedmc
