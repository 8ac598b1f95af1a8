// bipedmc merge OUT SHARD.h5... [--force]: one campaign file from the files of its shards.
#include <iostream>
#include <memory>

#include "campaign/campaign_merge.hpp"
#include "cli/commands.hpp"

namespace bipedmc::cli {

namespace {

struct MergeArgs {
  std::string out;
  std::vector<std::string> inputs;
  bool force = false;
};

int run(const MergeArgs& args) {
  try {
    const MergeSummary s = merge_campaigns(args.out, args.inputs, args.force);
    std::cout << "merged          " << args.inputs.size() << " files into " << args.out << ": " << s.done
              << " of " << s.samples << " samples done\n";
    return s.done == s.samples ? kExitOk : kExitRunFailed;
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
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
