#include "app/margins.hpp"

#include <sstream>

#include "base/errors.hpp"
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

} // namespace bipedmc
