// bipedmc sensitivity STUDY [--samples N] [--morris R] [--bootstrap B] [--threads K] [--out FILE.h5]
// [--report FILE.md] [--force] [--quiet]: variance-based sensitivity of every headline metric to
// the active coordinates of the study's uncertainty box (app/sensitivity_analysis.hpp, where the
// method is described).  Written: an HDF5 file (points, values, indices) and a Markdown report
// with the Sobol' ranking beside the PRCC ranking and their disagreements.
// Exit status 0, 1 when an evaluation failed (its metric is then not estimated), 2 bad input
// or refusal, 3 output not written.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/sensitivity_analysis.hpp"
#include "base/errors.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"

namespace bipedmc::cli {

namespace {

struct SensitivityArgs {
  std::string study, out, report;
  SensitivityOptions options;
  bool force = false, quiet = false;
};

int run(const SensitivityArgs& a) {
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  const std::string out =
      a.out.empty() ? std::filesystem::path(a.study).stem().string() + "_sensitivity.h5" : a.out;
  const std::string report =
      a.report.empty() ? (std::filesystem::path(out).replace_extension("").string() + ".md") : a.report;
  try {
    for (const std::string& p : {out, report})
      if (!a.force && std::filesystem::exists(p)) throw OutputExists(p);
    SensitivityOptions options = a.options;
    options.progress = !a.quiet;
    const SensitivityAnalysis analysis = sensitivity_analysis(study, options);
    write_sensitivity(out, analysis, true);
    const std::string md = sensitivity_markdown(analysis);
    write_text_file_atomically(report, md, true);
    if (!a.quiet) std::cout << md;
    std::ostringstream wall;
    wall << std::fixed << std::setprecision(1) << analysis.wall_time;
    std::cout << "wrote " << out << " and " << report << " (" << analysis.simulations() << " simulations, "
              << wall.str() << " s)\n";
    return analysis.failed > 0 ? kExitRunFailed : kExitOk;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_sensitivity_command(CLI::App& app) {
  auto args = std::make_shared<SensitivityArgs>();
  CLI::App* sub = app.add_subcommand(
      "sensitivity",
      "Sobol' indices (Saltelli design), Morris screening and PRCC of every headline metric over the box");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  add_integer_option(sub, "--samples,-n", args->options.samples, 2L, 1L << 30,
                     "N of the Saltelli design (N (d + 2) simulations)");
  add_integer_option(sub, "--morris", args->options.morris, 0, 100000,
                     "Morris trajectories R (R (d + 1) simulations; 0: no screening)");
  add_integer_option(sub, "--bootstrap", args->options.bootstrap, 10, 100000,
                     "Bootstrap resamples of the index intervals");
  add_integer_option(sub, "--threads,-j", args->options.threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  sub->add_option("--out,-o", args->out, "HDF5 output (default: <study stem>_sensitivity.h5)");
  sub->add_option("--report", args->report, "Markdown report (default: the output with .md)");
  sub->add_flag("--force", args->force, "Replace existing outputs");
  sub->add_flag("--quiet,-q", args->quiet, "No progress and no report on stdout");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
