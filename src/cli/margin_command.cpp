// bipedmc margin STUDY [--json FILE] [--markdown FILE] [--samples N] [--evaluations B] [--seed S]
// [--threads K] [--only PHASES] [--write-study POINT.toml] [--force] [--quiet]: robustness margins of a study
// against its [requirements] (src/margin/README.md): the largest scale k of the uncertainty box at which
// every requirement holds at the worst case found (deterministic) and at which the yield target holds
// (probabilistic), one-at-a-time margins of every parameter and group, and the same bisection over
// the initial-state error.  Exit status 0 (k* >= 1), 1 (the study's own box fails at its worst
// case, k*_det < 1), 2 bad input or no [requirements], 3 output not written, 128 + signal.
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/margins.hpp"
#include "base/errors.hpp"
#include "campaign/worst_case_phase.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "exec/atomic_file.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_writer.hpp"
#include "margin/margin.hpp"

namespace bipedmc::cli {

namespace {

struct MarginArgs {
  std::string study, json, markdown, write_study;
  MarginRequest request;
  bool seed_given = false;
  unsigned long long seed = 0;
  bool force = false, quiet = false;
};

std::string default_path(const std::string& study, const char* suffix) {
  return std::filesystem::path(study).stem().string() + suffix;
}

int run(const MarginArgs& a) {
  // SIGINT / SIGTERM only set the stop flag from here until the process exits, as in campaign:
  // a signal after the work (while the JSON and markdown are written, or in the teardown) no longer kills it
  // by the default action; one during the work stops it with 128 + sig (exec/stop_signal.hpp).
  hold_stop_signals();
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  try {
    const std::string json = a.json.empty() ? default_path(a.study, "_margin.json") : a.json;
    const std::string md = a.markdown.empty() ? default_path(a.study, "_margin.md") : a.markdown;
    check_output_path("--json", json, replace_if(a.force));
    check_output_path("--markdown", md, replace_if(a.force));
    if (!a.write_study.empty()) {
      check_output_path("--write-study", a.write_study, replace_if(a.force));
      const std::string& only = a.request.only;
      if (!only.empty() && ("," + only + ",").find(",parameters,") == std::string::npos &&
          ("," + only + ",").find(",initial,") == std::string::npos)
        throw UsageError(
            "--write-study writes a point of the parameter or initial-state axis: add parameters "
            "or initial to --only " +
            only);
    }
    MarginRequest request = a.request;
    if (a.seed_given) request.seed = a.seed;
    request.progress = !a.quiet;
    Margins m;
    try {
      m = margins(study, request);
    } catch (const SearchInterrupted& e) {
      std::cerr << "bipedmc: " << e.what() << " during the margins of " << a.study << "; nothing written\n";
      return 128 + e.signal();
    }
    // The deciding point as a study, formatted before anything is written (a refusal leaves no file).
    std::string point_text, point_what;
    if (!a.write_study.empty()) {
      const MarginPoint p = margin_point(study, m);
      point_what = p.what;
      point_text = format_study_toml(p.study, p.what + " of bipedmc margin " + a.study +
                                                  ", written by --write-study; bipedmc simulate runs it");
    }
    write_text_file_atomically(json, m.json, true);
    write_text_file_atomically(md, m.markdown, true);
    if (!a.write_study.empty()) write_text_file_atomically(a.write_study, point_text, true);
    std::cout << "margin          " << margin::headline_sentence(m.result) << "\n";
    std::cout << "simulations     " << m.result.simulations << " in " << m.result.wall_time << " s on "
              << m.result.threads << " threads\nwrote           " << json << "\nwrote           " << md
              << "\n";
    if (!a.write_study.empty())
      std::cout << "wrote           " << a.write_study << " (" << point_what << "; bipedmc simulate "
                << a.write_study << " runs it)\n";
    return m.fails_own_study ? kExitRunFailed : kExitOk;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_margin_command(CLI::App& app) {
  auto args = std::make_shared<MarginArgs>();
  CLI::App* sub = app.add_subcommand(
      "margin", "Robustness margins: the largest scale of the uncertainty box (and of each parameter alone) "
                "at which the [requirements] still hold");
  sub->add_option("study", args->study, "Study file (TOML) with a [requirements] section")->required();
  sub->add_option("--json", args->json, "Margin file (JSON; default: <study stem>_margin.json)");
  sub->add_option("--markdown", args->markdown, "Markdown summary (default: <study stem>_margin.md)");
  add_integer_option(sub, "--samples,-n", args->request.samples, 1L, 10000000L,
                     "Samples per level of the probabilistic margins (default: margin.samples)");
  add_integer_option(sub, "--evaluations", args->request.evaluations, 0, 1000000,
                     "NLopt simulations per requirement and level (default: margin.evaluations)");
  add_integer_option(sub, "--seed", args->seed, 0ULL, std::numeric_limits<unsigned long long>::max(),
                     "Seed of the campaigns of every level (default: campaign.seed)",
                     [args] { args->seed_given = true; });
  add_integer_option(sub, "--threads,-j", args->request.threads, 0, kMaxThreads,
                     "OpenMP threads (default: campaign.threads; 0 there: all cores)");
  sub->add_option("--only", args->request.only,
                  "Comma-separated phases: parameters (box scale), oat (one at a time), initial "
                  "(initial-state axis), control_rate (minimum control rate), delay (largest delay); "
                  "default all, the last two when implementation.control_rate > 0");
  sub->add_option(
      "--write-study", args->write_study,
      "Write the deciding point (the parameter box's failing point, else the initial state's) as a "
      "study that bipedmc simulate runs");
  sub->add_flag("--force", args->force, "Replace an existing --json, --markdown or --write-study file");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress on stderr (the summary lines on stdout, the result, are still printed)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
