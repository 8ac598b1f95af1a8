// One campaign sample as a pure function of (scenario, uncertainty box, sampled values and
// implementation factors).
#pragma once

#include <atomic>
#include <string>

#include "campaign/point.hpp"
#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "sim/sensor.hpp"
#include "sim/simulate.hpp"
#include "sim/simulation_result.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// The scenario with sample values v applied: perturbation mode from the uncertainty box,
/// errors and initial state error from the sampled values, and the implementation factors f
/// (NaN entries keep the scenario's value; with_factors in uq/implementation_uncertainty_config.hpp).
Scenario scenario_for_sample(const Scenario& scenario, const UncertaintyConfig& box,
                             const std::array<double, kNumSampled>& v, const FactorValues& f = no_factors());

/// Simulates one sampled parameter set; never throws for a numerical or design failure
/// (the result's status and message say what happened; a DesignError of the offline design is
/// the design failure design_infeasible or design_unreachable).  A nonzero `*cancel` during the
/// integration throws ode::Cancelled (the sample stays pending).
/// `stream` keys the sensing noise (sim/sensor.hpp): (the campaign's seed, sample index).
/// `after`: the series end at a slip or a lost contact (kEnd), or go on with the contact held.
SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v,
                                 const std::atomic<int>* cancel = nullptr, const SensingStream& stream = {},
                                 AfterFailure after = AfterFailure::kEnd);
/// The same with the sample's implementation factors f applied.
SimulationResult simulate_sample(const Scenario& scenario, const UncertaintyConfig& box,
                                 const std::array<double, kNumSampled>& v, const FactorValues& f,
                                 const std::atomic<int>* cancel = nullptr, const SensingStream& stream = {},
                                 AfterFailure after = AfterFailure::kEnd);

/// A point of the box evaluated twice from one simulation: as the robot runs (the series end at
/// a slip or a lost contact: censored metrics) and with the contact held (the uncensored values
/// of the same motion, which does not depend on the contact until it fails).  The worst-case
/// search ranks points by `held` and stores `metrics` (src/campaign/README.md, "Failures").
struct PointEvaluation {
  SampleMetrics metrics; ///< as the robot runs; its status
  SampleMetrics held;    ///< the contact held (== metrics but for a contact failure); the same status
  std::string message;   ///< the failure reason (empty when ok)
};
/// A point of the study's own box, its scenario (with any implementation factors already in
/// study.implementation) and the sensing noise of stream (campaign.seed, `sample`): 0 for a
/// point the search makes, a campaign sample's index for that sample.
PointEvaluation evaluate_point(const CampaignStudy& study, const std::array<double, kNumSampled>& v,
                               std::uint64_t sample = 0);
/// The same for a Point: its values, its implementation factors (NaN: the study's) and its
/// noise stream (campaign.seed, p.stream); evaluate_point(study, v, s) is
/// evaluate_point(study, Point{v, no_factors(), s}).
PointEvaluation evaluate_point(const CampaignStudy& study, const Point& p);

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
