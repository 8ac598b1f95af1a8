// bipedmc search FILE [--threads K]: the worst-case search phase of a complete campaign file
// (src/campaign/worst_case_phase.hpp), stored in the file as /worst_case.  `campaign` and
// `merge` run the same phase when their file is complete (unless --no-search); this command
// adds it to a file made without it (--no-search, an older bipedmc) or replaces it.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/campaign_pipeline.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/worst_case_phase.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"

namespace bipedmc::cli {

void print_search_line(const SearchPhase& phase) {
  // A value that does not exist reads n/a, never nan.
  const auto value = [](double v) {
    std::ostringstream t;
    if (std::isnan(v))
      t << "n/a";
    else
      t << std::setprecision(4) << v;
    return t.str();
  };
  std::cout << "worst case     ";
  for (const WorstCaseObjective& o : phase.search.objectives) {
    std::cout << " " << o.name << " " << value(o.sampled_max);
    if (o.sampled_failures > 0) std::cout << " (" << o.sampled_failures << " failed)";
    std::cout << " -> " << value(o.searched_max);
  }
  std::cout << std::setprecision(6) << " (" << phase.simulations() << " simulations in " << phase.seconds
            << " s, stored in /worst_case)\n";
}

int report_phase_error(const std::string& file) {
  try {
    throw;
  } catch (const SearchInterrupted& e) {
    std::cerr << "bipedmc: " << e.what() << " during the worst-case search of " << file
              << "; nothing of it was stored (the samples are kept): campaign --resume or bipedmc search "
                 "runs it\n";
    return 128 + e.signal();
  } catch (const CampaignRefused& e) {
    std::cerr << "bipedmc: cannot search " << file << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << file << ": the stored study does not parse: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const InputError& e) { // a damaged or unreadable file (issue #31)
    std::cerr << "bipedmc: cannot search " << file << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: worst-case search of " << file
              << " failed (the file keeps its samples): " << e.what() << "\n";
    return kExitIoError;
  }
}

int run_search_phase(const std::string& file, int threads, bool progress) {
  if (!std::filesystem::exists(file)) {
    std::cerr << "bipedmc: cannot search " << file << ": no such file\n";
    return kExitBadInput;
  }
  try {
    print_search_line(bipedmc::run_search_phase(file, threads, progress));
  } catch (...) {
    return report_phase_error(file);
  }
  return kExitOk;
}

namespace {

struct SearchArgs {
  std::string file;
  int threads = 0;
};

} // namespace

std::function<int()> add_search_command(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  CLI::App* sub = app.add_subcommand(
      "search", "Worst-case search of a complete campaign file, stored in it (campaign runs it by default)");
  sub->add_option("file", args->file, "Campaign file")->required();
  add_integer_option(sub, "--threads,-j", args->threads, 0, kMaxThreads,
                     "OpenMP threads (0 = all cores; the result does not depend on it)");
  return [args] {
    // SIGINT / SIGTERM only set the stop flag from here until the process exits, as in campaign:
    // a signal after the work (while the search is stored, or in the teardown) no longer kills it by the
    // default action; one during the work stops it with 128 + sig (exec/stop_signal.hpp).
    hold_stop_signals();
    return run_search_phase(args->file, args->threads);
  };
}

} // namespace bipedmc::cli
