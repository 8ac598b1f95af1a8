// One campaign sample as a pure function of (scenario, uncertainty box, sampled values and
// implementation factors).
#pragma once

#include <atomic>
#include <string>

#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "sim/sensor.hpp"
#include "sim/simulation_result.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// The scenario with sample values v applied: perturbation mode from the uncertainty box,
/// errors and initial state error from the sampled values, and the implementation factors f
/// (NaN entries keep the scenario's value; with_factors in uq/implementation_uncertainty_config.hpp).
Scenario scenario_for_sample(const Scenario& scenario, const UncertaintyConfig& box,
                             const std::array<double, kNumSampled>& v, const FactorValues& f = no_factors());

/// Simulates one sampled parameter set; never throws for a numerical or design failure
/// (the result's status and message say what happened).  A nonzero `*cancel` during the
/// integration throws ode::Cancelled (the sample stays pending).
/// `stream` keys the sensing noise (sim/sensor.hpp): (the campaign's seed, sample index).
SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v,
                                 const std::atomic<int>* cancel = nullptr, const SensingStream& stream = {});
/// The same with the sample's implementation factors f applied.
SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v, const FactorValues& f,
                                 const std::atomic<int>* cancel = nullptr, const SensingStream& stream = {});

/// Metrics of sample values v; `message` receives the failure reason (empty when ok).
SampleMetrics evaluate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                              const std::array<double, kNumSampled>& v, std::string& message,
                              const std::atomic<int>* cancel = nullptr, const SensingStream& stream = {});
/// The same with the sample's implementation factors f applied.
SampleMetrics evaluate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                              const std::array<double, kNumSampled>& v, const FactorValues& f,
                              std::string& message, const std::atomic<int>* cancel = nullptr,
                              const SensingStream& stream = {});

/// The same for a campaign study's own scenario and box; the sensing noise of sample
/// `sample` of the study's campaign.seed (0: a point that is not a campaign sample).
inline SimulationResult simulate_sample(const CampaignStudy& study, const std::array<double, kNumSampled>& v,
                                        std::uint64_t sample = 0) {
  return simulate_sample(study, study.uncertainty, v, nullptr, SensingStream{study.campaign.seed, sample});
}
inline SampleMetrics evaluate_sample(const CampaignStudy& study, const std::array<double, kNumSampled>& v,
                                     std::string& message) {
  return evaluate_sample(study, study.uncertainty, v, message, nullptr,
                         SensingStream{study.campaign.seed, 0});
}

} // namespace bipedmc
