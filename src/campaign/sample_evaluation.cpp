#include "campaign/sample_evaluation.hpp"

#include "control/lyapunov_design.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {

Scenario scenario_for_sample(const Scenario& scenario, const UncertaintyConfig& box,
                             const std::array<double, kNumSampled>& v) {
  Scenario s = scenario;
  s.perturbation.mode = box.mode;
  s.perturbation.errors = relative_errors_of(v);
  s.initial = initial_error_of(v);
  return s;
}

SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v, const std::atomic<int>* cancel,
                                 const SensingStream& stream) {
  try {
    SimulationSetup setup = make_setup(scenario, box.mode, relative_errors_of(v));
    setup.sensing_stream = stream;
    return simulate(setup, initial_error_of(v), scenario.integrator, cancel);
  } catch (const DesignError& e) {
    SimulationResult r;
    r.status =
        e.kind() == DesignError::Kind::kUnreachable ? SimStatus::kUnreachable : SimStatus::kDesignInfeasible;
    r.message = std::string("controller design: ") + e.what();
    return r;
  }
}

SampleMetrics evaluate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                              const std::array<double, kNumSampled>& v, std::string& message,
                              const std::atomic<int>* cancel, const SensingStream& stream) {
  const SimulationResult r = simulate_sample(scenario, box, v, cancel, stream);
  SampleMetrics m;
  compute_metrics(r, m);
  message = r.message;
  return m;
}

} // namespace bipedmc
