// bipedmc compare BASELINE CANDIDATE [--alpha A] [--bootstrap B] [--tolerance NAME=VALUE[%]]...
// [--allow-incomplete] [--unpaired] [--json FILE] [--html FILE]: statistical regression test
// between two campaigns of the same uncertainty box, paired when they share their samples
// (src/report/compare.hpp), printed as Markdown (--html: also as one self-contained page,
// report/report_html.hpp).  Exit status 0 same or improved, 1 regressed,
// 2 refused (another box, an incomplete campaign) or bad input.
#include <iostream>
#include <memory>

#include "campaign/campaign_file.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"
#include "report/compare.hpp"
#include "report/report_html.hpp"

namespace bipedmc::cli {

namespace {

struct CompareArgs {
  std::string baseline, candidate, json, html;
  std::vector<std::string> tolerances;
  CompareOptions options;
};

int run(CompareArgs args) {
  nlohmann::ordered_json comparison;
  try {
    for (const std::string& spec : args.tolerances) {
      const auto [name, t] = parse_tolerance(spec);
      args.options.tolerances[name] = t;
    }
  } catch (const UsageError& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    comparison = compare_campaigns(args.baseline, args.candidate, args.options);
  } catch (const RefusalError& e) {
    std::cerr << "bipedmc: refusing to compare " << args.baseline << " and " << args.candidate << ": "
              << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: cannot compare " << args.baseline << " and " << args.candidate << ": " << e.what()
              << "\n";
    return kExitBadInput;
  }
  if (!args.json.empty()) {
    try {
      write_text_file_atomically(args.json, comparison.dump(2) + "\n", true);
    } catch (...) {
      return report_error(); // OutputError: "cannot write <file>: <reason>", 3
    }
  }
  if (!args.html.empty()) {
    try {
      write_text_file_atomically(args.html, compare_html(comparison), true);
    } catch (...) {
      return report_error();
    }
  }
  std::cout << compare_markdown(comparison);
  if (!args.json.empty()) std::cout << "\nwrote " << args.json << "\n";
  if (!args.html.empty()) std::cout << "\nwrote " << args.html << "\n";
  return comparison["verdict"] == "regressed" ? kExitRunFailed : kExitOk;
}

} // namespace

std::function<int()> add_compare_command(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* sub = app.add_subcommand(
      "compare", "Statistical regression test of a candidate campaign against a baseline of the same box");
  sub->add_option("baseline", args->baseline, "Baseline campaign file")->required();
  sub->add_option("candidate", args->candidate, "Candidate campaign file")->required();
  sub->add_option("--alpha", args->options.alpha,
                  "False-alarm rate of the verdict (Bonferroni over the tests)")
      ->check(CLI::Range(1e-12, 0.5));
  add_integer_option(sub, "--bootstrap", args->options.bootstrap, decltype(args->options.bootstrap){100},
                     decltype(args->options.bootstrap){1000000},
                     "Bootstrap resamples of the quantile-shift intervals");
  sub->add_option(
         "--tolerance", args->tolerances,
         "Equivalence margin NAME=VALUE (metric unit) or NAME=VALUE% (of the baseline quantile; for "
         "failure_rate / mu_exceedance_rate: percentage points); NAME a headline metric, a rate or all; "
         "repeatable")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_flag("--allow-incomplete", args->options.allow_incomplete,
                "Compare a campaign with pending samples (flagged) instead of refusing");
  sub->add_flag("--unpaired", args->options.unpaired,
                "Use the unpaired tests (KS, Fisher) even when the campaigns share their samples");
  sub->add_option("--json", args->json, "Also write the comparison as JSON to FILE");
  sub->add_option("--html", args->html, "Also write the comparison as one self-contained HTML page to FILE");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
