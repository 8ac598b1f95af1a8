// The phases of a complete campaign file on the command line (src/app/campaign_pipeline.hpp):
// `campaign` and `merge` run them the same way, printing the verdict line once the
// requirements are stored and the search line once the search is.
#include <iostream>

#include "app/campaign_pipeline.hpp"
#include "campaign/worst_case_phase.hpp"
#include "cli/commands.hpp"

namespace bipedmc::cli {

int run_campaign_phases(const std::string& file, bool search, int threads, bool progress, int& verdict) {
  verdict = -1;
  bool requirements_done = false;
  try {
    const CampaignPhases phases =
        bipedmc::run_campaign_phases(file, search, threads, progress, [&](const RequirementResults& r) {
          std::cout << verdict_line(r) << "\n";
          requirements_done = true;
        });
    requirements_done = true;
    verdict = phases.verdict_status();
    if (phases.search) print_search_line(*phases.search);
    return kExitOk;
  } catch (const SearchInterrupted&) {
    // A stop during the search of a study without requirements (on_requirements is then never
    // called): 128 + signal, as after requirements.
    return report_phase_error(file);
  } catch (...) {
    if (!requirements_done) return report_error("cannot evaluate the requirements of " + file + ": ");
    return report_phase_error(file);
  }
}

} // namespace bipedmc::cli
