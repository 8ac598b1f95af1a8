// bipedmc merge OUT SHARD.h5... [--force] [--no-search] [--threads K]: one campaign file from the
// files of its shards; when it is complete, the worst-case search phase as a campaign runs it.
#include <iostream>
#include <limits>
#include <memory>

#include "campaign/campaign_file.hpp"
#include "campaign/campaign_merge.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "exec/stop_signal.hpp"
#include "io/build_attributes.hpp"

namespace bipedmc::cli {

namespace {

struct MergeArgs {
  std::string out;
  std::vector<std::string> inputs;
  bool force = false;
  bool no_search = false;
  int threads = 0;
};

int run(const MergeArgs& args) {
  try {
    check_output_path("", args.out); // existing: --force, decided by merge_campaigns
    const MergeSummary s = merge_campaigns(args.out, args.inputs, args.force);
    // The merged file is published (a signal during the merge ends it by the default action,
    // the file written whole or not at all: exec/atomic_file.hpp): from here until the process exits SIGINT /
    // SIGTERM only set the stop flag, as in campaign, so that one before the search stops the search (128 +
    // sig) and one after it, or in the teardown, no longer kills the process (exec/stop_signal.hpp).
    hold_stop_signals();
    std::cout << "merged          " << args.inputs.size() << " files into " << args.out << ": " << s.done
              << " of " << s.samples << " samples done\n";
    if (s.done != s.samples) {
      std::cerr
          << "bipedmc: " << s.samples - s.done << " of " << s.samples << " samples are still pending in "
          << args.out
          << ": the inputs do not cover every shard (merge all K files of --shard k/K, or complete it with "
             "`bipedmc campaign STUDY --resume --out "
          << args.out << "`); no worst-case search until it is complete\n";
      return kExitRunFailed;
    }
    // As a campaign that completes: the requirements and their verdict, then the search; the
    // verdict decides the status unless the search fails or is interrupted.
    // Shards of another instruction set merge (the merge computes nothing), but their search
    // would be this build's simulations: left to a build of theirs, said on stdout.
    const std::string isa = CampaignFile::open_read(args.out).identity().isa;
    const bool searchable = isa == kBuildIsa;
    int verdict = -1;
    const int searched =
        run_campaign_phases(args.out, !args.no_search && searchable, args.threads, true, verdict);
    if (!args.no_search && !searchable)
      std::cout << "search          not run: "
                << another_isa_reason(args.out, isa, kBuildIsa, "worst-case search", "campaign", "search")
                << "\n";
    if (searched != kExitOk) return searched;
    return verdict >= 0 ? verdict : kExitOk;
  } catch (...) {
    // 2 for inputs that do not merge (InputError, CampaignMismatch) or an existing output
    // without --force; 3 when the merged file cannot be written.
    return report_error("cannot merge: ");
  }
}

} // namespace

std::function<int()> add_merge_command(CLI::App& app) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* sub = app.add_subcommand("merge", "Merge the files of a sharded campaign (--shard k/K) into one");
  sub->add_option("out", args->out, "Merged campaign file")->required();
  sub->add_option("inputs", args->inputs, "Shard files")->required();
  sub->add_flag("--force", args->force, "Replace an existing output file");
  sub->add_flag("--no-search", args->no_search, "Skip the worst-case search of the merged campaign");
  add_integer_option(sub, "--threads,-j", args->threads, 0, kMaxThreads,
                     "Threads of the worst-case search (0 = all cores)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
