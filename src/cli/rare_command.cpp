// bipedmc rare STUDY --metric NAME --limit VALUE [--samples N] [--p0 P] [--seed S] [--threads K]
// [--json FILE]: probability that a headline metric is worse than a limit over the study's
// uncertainty box, by subset simulation (app/rare_event.hpp, where the method is described).
// Exit status 0, 2 bad input, 3 output not written.
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>

#include "app/rare_event.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"

namespace bipedmc::cli {

namespace {

struct RareArgs {
  std::string study, json;
  RareEventOptions options;
  bool quiet = false;
};

int run(const RareArgs& a) {
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  try {
    RareEventOptions options = a.options;
    options.progress = !a.quiet;
    const RareEvent r = rare_event(study, options);
    std::cout << rare_event_text(r);
    if (!a.json.empty()) write_text_file_atomically(a.json, rare_event_json(r).dump(2) + "\n", true);
    return kExitOk;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_rare_command(CLI::App& app) {
  auto args = std::make_shared<RareArgs>();
  args->options.limit = std::numeric_limits<double>::quiet_NaN();
  CLI::App* sub = app.add_subcommand(
      "rare", "Probability of a headline metric worse than a limit over the box, by subset simulation");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  sub->add_option("--metric", args->options.metric, "Headline metric (e.g. mu_required)")->required();
  sub->add_option("--limit", args->options.limit,
                  "Failure: the metric at or beyond this value (>= , or <= when low is bad)")
      ->required();
  add_integer_option(sub, "--samples,-n", args->options.subset.n, 10L, 10000000L,
                     "Samples per level (N p0 and 1/p0 integers)");
  sub->add_option("--p0", args->options.subset.p0, "Conditional probability of each level")
      ->check(CLI::Range(0.01, 0.5));
  add_integer_option(sub, "--seed", args->options.subset.seed, std::uint64_t{0},
                     std::numeric_limits<std::uint64_t>::max(), "Seed of the chains");
  add_integer_option(sub, "--threads,-j", args->options.threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  sub->add_option("--json", args->json, "Also write the result as JSON to FILE");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress output (the summary lines on stdout, the result, are still printed)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
