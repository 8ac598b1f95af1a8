#include "app/campaign_pipeline.hpp"

#include <chrono>

#include "campaign/campaign_file.hpp"
#include "campaign/worst_case_phase.hpp"
#include "exec/stop_signal.hpp"

namespace bipedmc {

long SearchPhase::simulations() const {
  long n = static_cast<long>(search.corners.size()) + search.held_evaluations;
  for (const WorstCaseObjective& o : search.objectives)
    for (const WorstCaseRun& r : o.runs)
      n += r.evaluations;
  return n;
}

SearchPhase run_search_phase(const std::string& file, int threads, bool progress) {
  const auto start = std::chrono::steady_clock::now();
  SearchPhase phase;
  {
    const StopSignalGuard signals; // SIGINT / SIGTERM end the search after the start in flight
    phase.search = add_worst_case_search(file, threads, progress);
  }
  phase.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return phase;
}

int CampaignPhases::verdict_status() const {
  return requirements && requirements->has_target ? verdict_exit_status(requirements->verdict.verdict) : -1;
}

CampaignPhases run_campaign_phases(const std::string& file, bool search, int threads, bool progress,
                                   const std::function<void(const RequirementResults&)>& on_requirements) {
  CampaignPhases out;
  RequirementResults r = add_requirement_results(file); // nothing stored when the study states none
  if (!r.list.empty()) {
    out.requirements = std::move(r);
    if (on_requirements) on_requirements(*out.requirements);
  }
  bool stored = false;
  if (search) stored = CampaignFile::open_read(file).has_worst_case();
  if (search && !stored) out.search = run_search_phase(file, threads, progress);
  return out;
}

} // namespace bipedmc
