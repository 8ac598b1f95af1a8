// bipedmc campaign STUDY [--samples N] [--threads K] [--seed S] [--out FILE] [--resume] [--force] [--shard
// k/K] [--no-search]: the samples, then (once every sample is done) the worst-case search phase.
#include <algorithm>
#include <charconv>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/campaign_size.hpp"
#include "campaign/mpi_campaign.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"

namespace bipedmc::cli {

namespace {

struct CampaignArgs {
  std::string study;
  CampaignOptions options;
  std::string shard;
  bool quiet = false;
  bool no_search = false;
};

/// "k/K" with 0 <= k < K (both fit an int).
bool parse_shard(const std::string& text, int& index, int& count) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return false;
  const auto parse = [](const char* first, const char* last, int& out) {
    const auto [end, ec] = std::from_chars(first, last, out);
    return ec == std::errc() && end == last && first != last;
  };
  const char* s = text.data();
  return parse(s, s + slash, index) && parse(s + slash + 1, s + text.size(), count) && count >= 1 &&
         index >= 0 && index < count;
}

void print_summary(const CampaignSummary& s, const std::string& out) {
  std::cout << "campaign        " << out << "\n";
  std::cout << "samples         " << s.done << " of " << s.samples << " done (" << s.computed
            << " computed by this run in " << s.wall_time << " s";
  if (s.computed > 0 && s.wall_time > 0.0)
    std::cout << ", " << static_cast<double>(s.computed) / s.wall_time << " samples/s";
  std::cout << ")\nstatus         ";
  for (int c = 0; c < kNumSimStatus; ++c)
    std::cout << " " << to_string(static_cast<SimStatus>(c)) << " " << s.counts[static_cast<size_t>(c)];
  std::cout << "\n";
}

/// One line when samples left their boundary layer after the reaching phase (metric
/// s_outside_fraction > 0): the bound 2 epsilon/(e Lambda) does not cover them.  Over the samples
/// with a trajectory: those that ended ok, and those that slipped or lost contact, by their rows
/// up to the failure (src/campaign/README.md, "Failures").
void print_boundary_layer_exits(const std::string& path) {
  try {
    // A file of an older metric layout may lack the metric: no line, and no block read.
    const CampaignData header = load_campaign_header(path);
    if (!header.compatible_layout()) return;
    const bool stored = std::find(header.missing_metrics.begin(), header.missing_metrics.end(),
                                  kSOutsideFraction) == header.missing_metrics.end();
    if (!stored) return;
    long left = 0, left_then_failed = 0, with_rows = 0;
    for_each_sample_block(header, [&](const CampaignData& d) {
      for (long i = 0; i < d.rows(); ++i) {
        const std::optional<SimStatus> s = status_of(d.status[static_cast<size_t>(i)]);
        const bool failed = s && is_contact_failure(*s);
        if (s != SimStatus::kOk && !failed) continue;
        ++with_rows;
        bool any = false;
        for (int c = 0; c < kNumCoords; ++c)
          any = any || d.at(kSOutsideFraction, i, c) > 0.0;
        left += any;
        left_then_failed += any && failed;
      }
    });
    if (stored && left > 0) {
      std::cout << "boundary layer  " << left << " of " << with_rows
                << " samples left |s_i| <= epsilon_i after first entering it (metric s_outside_fraction";
      if (left_then_failed > 0)
        std::cout << "; " << left_then_failed << " of them before they slipped or lost contact";
      std::cout << "); the tracking bound 2 epsilon/(e Lambda) does not cover them\n";
    }
  } catch (const std::exception&) {
    // a diagnostic line only: the campaign's result and status do not depend on it
  }
}

int report(const CampaignSummary& summary, const std::string& out);

int run(const CampaignArgs& args) {
  // SIGINT / SIGTERM stop the run over all its phases, also between them and after them: a
  // signal never kills it by its default action once the file exists (exec/stop_signal.hpp).
  hold_stop_signals();
  StudyConfig study;
  if (!load_study_or_report(args.study, study)) return kExitBadInput;
  CampaignOptions opt = args.options;
  if (opt.resume && opt.force) {
    std::cerr << "bipedmc: --resume and --force exclude each other\n";
    return kExitBadInput;
  }
  if (!args.shard.empty() && !parse_shard(args.shard, opt.shard_index, opt.shard_count)) {
    std::cerr << "bipedmc: --shard must be k/K with 0 <= k < K, got '" << args.shard << "'\n";
    return kExitBadInput;
  }
  if (opt.out.empty()) opt.out = std::filesystem::path(args.study).stem().string() + "_campaign.h5";
  opt.progress = !args.quiet;
  try {
    check_output_path("--out", opt.out); // existing: --force or --resume, decided by the runner
  } catch (...) {
    return report_error();
  }
  const bool mpi = MpiSession::size() > 1;
  CampaignSummary summary;
  try {
    summary = mpi ? run_campaign_mpi(study, opt) : run_campaign(study, opt);
  } catch (const MpiWorkerAbort& e) {
    return e.code(); // rank 0 printed why
  } catch (const CampaignCreationInterrupted& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return 128 + e.signal();
  } catch (...) {
    return report_run_error(args.study);
  }
  if (MpiSession::rank() != 0) return mpi_agree_exit_code(kExitOk);
  const int code = report(summary, opt.out);
  // The search phase once the file is complete (also when a resume completes it, or finds it
  // complete without a search, e.g. killed during the search).
  const bool complete = !summary.interrupted && summary.done == summary.samples;
  int verdict = -1; // the yield verdict's status when the study gives a target
  int searched = kExitOk;
  if (complete)
    searched =
        run_campaign_phases(opt.out, !args.no_search, opt.threads > 0 ? opt.threads : study.campaign.threads,
                            opt.progress, verdict);
  if (complete) print_boundary_layer_exits(opt.out);
  if (complete && searched == kExitOk) std::cout << "next            bipedmc report " << opt.out << "\n";
  // A verdict decides the status of a complete run (src/requirements/README.md): 0 pass,
  // 1 fail, 4 inconclusive, whatever the individual failures; an interrupted search still wins.
  if (searched != kExitOk) return mpi_agree_exit_code(searched);
  return mpi_agree_exit_code(verdict >= 0 ? verdict : code);
}

/// Prints the summary and returns the exit status of a finished run.
int report(const CampaignSummary& summary, const std::string& out) {
  print_summary(summary, out);
  if (summary.interrupted) {
    std::cerr << "bipedmc: interrupted by signal " << summary.signal << " after " << summary.done << " of "
              << summary.samples << " samples; every finished sample is kept, complete it with --resume\n";
    return 128 + summary.signal;
  }
  if (summary.failed() > 0) {
    std::cerr << "bipedmc: " << summary.failed() << " of " << summary.done
              << " samples failed or lost contact (recorded with their reason in /samples/status and "
                 "/samples/message)\n";
    return kExitRunFailed;
  }
  return kExitOk;
}

} // namespace

std::function<int()> add_campaign_command(CLI::App& app) {
  auto args = std::make_shared<CampaignArgs>();
  CLI::App* sub =
      app.add_subcommand("campaign", "Monte Carlo robustness campaign over the study's uncertainty box");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  add_integer_option(sub, "--samples,-n", args->options.samples, 1L, std::numeric_limits<long>::max(),
                     "Number of samples (default: the study's)");
  add_integer_option(sub, "--threads,-j", args->options.threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  add_integer_option(sub, "--seed", args->options.seed, 0ULL, std::numeric_limits<unsigned long long>::max(),
                     "Seed of the sampling (default: the study's)",
                     [args] { args->options.seed_given = true; });
  sub->add_option("--out,-o", args->options.out, "Campaign file (default: <study stem>_campaign.h5)");
  sub->add_flag("--resume", args->options.resume,
                "Complete an interrupted campaign file of the same study and seed");
  sub->add_flag("--force", args->options.force, "Replace an existing campaign file");
  sub->add_option("--shard", args->shard,
                  "Compute only shard k of K (blocks b with b % K == k); merge with `bipedmc merge`");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress output (the summary lines on stdout, the result, are still printed)");
  sub->add_flag("--no-search", args->no_search,
                "Skip the worst-case search phase once the samples are done (bipedmc search adds it later)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
