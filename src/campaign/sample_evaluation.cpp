#include "campaign/sample_evaluation.hpp"

#include <cmath>

#include "control/lyapunov_design.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {

namespace {

bool any_factor(const FactorValues& f) {
  for (double x : f)
    if (!std::isnan(x)) return true;
  return false;
}

} // namespace

Scenario scenario_for_sample(const Scenario& scenario, const UncertaintyConfig& box,
                             const std::array<double, kNumSampled>& v, const FactorValues& f) {
  Scenario s = scenario;
  s.perturbation.mode = box.mode;
  s.perturbation.errors = relative_errors_of(v);
  s.initial = initial_error_of(v);
  s.implementation = with_factors(scenario.implementation, f);
  return s;
}

SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v, const std::atomic<int>* cancel,
                                 const SensingStream& stream, AfterFailure after) {
  try {
    SimulationSetup setup = make_setup(scenario, box.mode, relative_errors_of(v));
    setup.sensing_stream = stream;
    return simulate(setup, initial_error_of(v), scenario.integrator, cancel, after);
  } catch (const DesignError& e) {
    // The offline design of (20)-(21) has no answer for this estimate: a design failure.
    SimulationResult r;
    r.status = e.kind() == DesignError::Kind::kUnreachable ? SimStatus::kDesignUnreachable
                                                           : SimStatus::kDesignInfeasible;
    r.message = std::string("controller design: ") + e.what();
    return r;
  }
}

SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v, const FactorValues& f,
                                 const std::atomic<int>* cancel, const SensingStream& stream,
                                 AfterFailure after) {
  if (!any_factor(f)) return simulate_sample(scenario, box, v, cancel, stream, after);
  Scenario s = scenario;
  s.implementation = with_factors(scenario.implementation, f);
  return simulate_sample(s, box, v, cancel, stream, after);
}

PointEvaluation evaluate_point(const CampaignStudy& study, const std::array<double, kNumSampled>& v,
                               std::uint64_t sample) {
  return evaluate_point(study, Point{v, no_factors(), sample});
}

PointEvaluation evaluate_point(const CampaignStudy& study, const Point& p) {
  SimulationResult r =
      simulate_sample(study, study.uncertainty, p.values, p.factors, nullptr,
                      SensingStream{study.campaign.seed, p.stream}, AfterFailure::kHoldContact);
  PointEvaluation e;
  compute_metrics(r, e.held);
  e.message = r.message;
  if (r.failure_row < 0) {
    e.metrics = e.held;
    return e;
  }
  // As the robot runs: the rows up to the failure (the same rows simulate gives with kEnd).
  truncate_rows(r, static_cast<int>(r.failure_row) + 1);
  compute_metrics(r, e.metrics);
  return e;
}

SampleMetrics evaluate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                              const std::array<double, kNumSampled>& v, std::string& message,
                              const std::atomic<int>* cancel, const SensingStream& stream) {
  return evaluate_sample(scenario, box, v, no_factors(), message, cancel, stream);
}

SampleMetrics evaluate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                              const std::array<double, kNumSampled>& v, const FactorValues& f,
                              std::string& message, const std::atomic<int>* cancel,
                              const SensingStream& stream) {
  const SimulationResult r = simulate_sample(scenario, box, v, f, cancel, stream);
  SampleMetrics m;
  compute_metrics(r, m);
  message = r.message;
  return m;
}

} // namespace bipedmc
