// bipedmc synthesize STUDY [--out FILE.h5] [--write-study OUT.toml] [--threads K] [--resume] [--force]
// [--quiet]: robust gain synthesis (src/synthesis/README.md): the gains of [synthesis]'s box that
// meet every requirement of [requirements] at the worst case the campaign's search finds in the
// study's box, by outer approximation, verified on the study's own campaign samples and margins.
// Exit status 0 (certified), 1 (no certified gains: the binding requirement is printed), 2 bad
// input, 3 output not written, 128 + signal (the file keeps every complete iteration: --resume).
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/synthesis_pipeline.hpp"
#include "campaign/worst_case_phase.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/stop_signal.hpp"

namespace bipedmc::cli {

namespace {

struct SynthesizeArgs {
  std::string study;
  SynthesisRequest request;
  bool quiet = false;
};

int run(SynthesizeArgs a) {
  hold_stop_signals();
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  if (a.request.out.empty()) a.request.out = std::filesystem::path(a.study).stem().string() + "_synthesis.h5";
  a.request.progress = !a.quiet;
  try {
    Synthesis s;
    try {
      s = synthesize_study(study, a.request);
    } catch (const SearchInterrupted& e) {
      std::cerr << "bipedmc: " << e.what() << " during the synthesis of " << a.study << "; " << a.request.out
                << " keeps every complete iteration, continue with --resume\n";
      return 128 + e.signal();
    }
    std::cout << s.summary << "wrote           " << a.request.out << "\n";
    if (!a.request.write_study.empty())
      std::cout << "study           " << a.request.write_study << " (the study with the "
                << (s.result.certified ? "certified" : "best, not certified,") << " gains)\n";
    return s.result.certified ? kExitOk : kExitRunFailed;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_synthesize_command(CLI::App& app) {
  auto args = std::make_shared<SynthesizeArgs>();
  CLI::App* sub = app.add_subcommand(
      "synthesize",
      "Robust gain synthesis: gains certified against [requirements] at the worst case of the box");
  sub->add_option("study", args->study, "Study file (TOML) with [requirements] and [synthesis]")->required();
  sub->add_option("--out,-o", args->request.out, "Synthesis file (default: <study stem>_synthesis.h5)");
  sub->add_option("--write-study", args->request.write_study, "Write the study with the synthesized gains");
  add_integer_option(sub, "--threads,-j", args->request.threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  sub->add_flag("--resume", args->request.resume, "Continue an interrupted synthesis file of the same study");
  sub->add_flag("--force", args->request.force, "Replace an existing synthesis file and --write-study file");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress output (the summary lines on stdout, the result, are still printed)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
