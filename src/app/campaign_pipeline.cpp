#include "app/campaign_pipeline.hpp"

#include <chrono>
#include <cstdint>
#include <vector>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/worst_case_phase.hpp"
#include "exec/stop_signal.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {

namespace {

/// /requirements of a campaign file (src/requirements/README.md): per sample and requirement
/// pass/fail, the counts and the verdict.
void write_requirements_group(H5Group& root, const RequirementResults& res) {
  H5Group g = root.create_group("requirements");
  g.write_string_attribute("description", "per-sample pass/fail of the study's [requirements] "
                                          "(src/requirements/README.md)");
  std::vector<std::string> names, conditions, units;
  std::vector<double> limits;
  for (const Requirement& q : res.list) {
    names.push_back(q.name);
    conditions.push_back(q.condition);
    units.push_back(q.units);
    limits.push_back(q.limit);
  }
  const auto n = static_cast<hsize_t>(res.samples), r = static_cast<hsize_t>(res.list.size());
  H5Dataset pass = g.write_dataset("pass", res.pass.data(), n, r);
  pass.write_strings_attribute("columns", names);
  pass.write_strings_attribute("conditions", conditions);
  pass.write_strings_attribute("units", units);
  pass.write_doubles_attribute("limits", limits);
  pass.write_string_attribute("description", "1 requirement met, 0 not met, -1 sample pending");
  g.write_dataset("all", res.all.data(), n)
      .write_string_attribute("description", "1 every requirement met, 0 not, -1 sample pending");
  std::vector<std::int64_t> met(res.met.begin(), res.met.end());
  g.write_dataset("met", met.data(), r).write_strings_attribute("columns", names);
  g.write_int_attribute("done", res.done);
  g.write_int_attribute("all_met", res.all_met);
  if (!res.has_target) return;
  const YieldVerdict& v = res.verdict;
  g.write_double_attribute("yield_target", v.target);
  g.write_double_attribute("confidence", v.level);
  g.write_double_attribute("yield", v.estimate);
  g.write_doubles_attribute("yield_interval", {v.lo, v.hi});
  g.write_string_attribute("verdict", to_string(v.verdict));
  g.write_int_attribute("more_samples", v.more_samples);
}

} // namespace

RequirementResults add_requirement_results(const std::string& path) {
  RequirementResults r = evaluate_requirements(load_campaign_header(path)); // samples streamed
  if (!r.list.empty())
    CampaignFile::store_group(path, "requirements",
                              [&](H5Group& root) { write_requirements_group(root, r); });
  return r;
}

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
