#include "campaign/sample_evaluation.hpp"

#include "control/lyapunov_design.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {

StudyConfig study_for_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v) {
  StudyConfig s = study;
  s.perturbation.mode = study.uncertainty.mode;
  s.perturbation.errors = relative_errors_of(v);
  s.initial = initial_error_of(v);
  return s;
}

SimulationResult simulate_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v) {
  const StudyConfig s = study_for_sample(study, v);
  try {
    const SimulationSetup setup = make_setup(s, s.perturbation.mode, s.perturbation.errors);
    return simulate(s, setup, s.initial);
  } catch (const DesignError& e) {
    SimulationResult r;
    r.status =
        e.kind() == DesignError::Kind::kUnreachable ? SimStatus::kUnreachable : SimStatus::kDesignInfeasible;
    r.message = std::string("controller design: ") + e.what();
    return r;
  }
}

SampleMetrics evaluate_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v,
                              std::string& message) {
  const SimulationResult r = simulate_sample(study, v);
  SampleMetrics m;
  compute_metrics(r, m);
  message = r.message;
  return m;
}

} // namespace bipedmc
