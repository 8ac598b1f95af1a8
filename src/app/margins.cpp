#include "app/margins.hpp"

#include <sstream>

#include "base/errors.hpp"
#include "campaign/sample_evaluation.hpp"
#include "exec/stop_signal.hpp"
#include "exec/thread_count.hpp"

namespace bipedmc {

Margins margins(const StudyConfig& study, const MarginRequest& request) {
  Margins m;
  m.config = study.margin;
  if (request.samples > 0) m.config.samples = request.samples;
  if (request.evaluations >= 0) m.config.evaluations = request.evaluations;
  margin::MarginOptions& o = m.options;
  o.threads = thread_count(request.threads, study.campaign.threads);
  o.seed = request.seed ? *request.seed : study.campaign.seed;
  o.progress = request.progress;
  // The implementation axes run by default when the study's controller is sampled.
  o.control_rate = o.delay = study.implementation.sampled();
  if (!request.only.empty()) {
    o.parameters = o.oat = o.initial = o.control_rate = o.delay = false;
    std::stringstream ss(request.only);
    std::string p;
    while (std::getline(ss, p, ',')) {
      if (p == "parameters")
        o.parameters = true;
      else if (p == "oat")
        o.oat = true;
      else if (p == "initial")
        o.initial = true;
      else if (p == "control_rate")
        o.control_rate = true;
      else if (p == "delay")
        o.delay = true;
      else
        throw UsageError("--only " + request.only + ": '" + p +
                         "' is not one of parameters, oat, initial, control_rate, delay");
    }
  }
  {
    const StopSignalGuard signals;
    m.result = margin::run_margins(study, m.config, o);
  }
  m.json = margin::margin_json(study, m.config, m.result);
  m.markdown = margin::margin_markdown(study, m.config, m.result);
  const bool fails_own_box = !m.result.parameters.det_levels.empty() && m.result.parameters.det.k_pass < 1.0;
  m.fails_own_study = fails_own_box || margin::fails_own_implementation(study, m.result);
  return m;
}

MarginPoint margin_point(const StudyConfig& study, const Margins& m) {
  const margin::AxisMargin* axis = nullptr;
  const margin::DeterministicLevel* level = nullptr;
  for (const margin::AxisMargin* a : {&m.result.parameters, &m.result.initial}) {
    if (axis == nullptr && !a->det_levels.empty() && a->det.k_fail < margin::kInf) {
      axis = a;
      level = &a->det_fail;
    }
  }
  if (axis == nullptr && !m.result.parameters.det_levels.empty()) {
    axis = &m.result.parameters;
    for (const margin::DeterministicLevel& L : axis->det_levels)
      if (level == nullptr || L.k > level->k) level = &L;
  }
  if (axis == nullptr)
    throw UsageError("--write-study writes a point of the parameter or initial-state axis: this margin ran "
                     "neither (see --only)");
  const bool fails = !level->pass;
  std::ostringstream what;
  what << (axis->axis == "parameters" ? "the parameter box's " : "the initial-state box's ")
       << (fails ? "failing point at k = " : "worst point (no failure) at k = ") << level->k;
  if (!level->found_by.empty()) what << " (" << level->found_by << ")";
  MarginPoint p{study, what.str()};
  // The level's box only gives the perturbation mode: the 26 values are absolute errors.
  const Scenario point = scenario_for_sample(study, axis->unit_box, level->worst.point, no_factors());
  p.study.perturbation = point.perturbation;
  p.study.initial = point.initial; // campaign.seed kept: the levels' stream (campaign.seed, 0)
  return p;
}

} // namespace bipedmc
