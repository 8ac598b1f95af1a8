// One campaign sample as a pure function of (study, sampler, index).
#pragma once

#include <string>

#include "campaign/sample_metrics.hpp"
#include "campaign/sampling.hpp"
#include "config/study_config.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// The study with sample values v applied: perturbation mode and errors from the
/// campaign's uncertainty box, initial state error from the sampled values.
StudyConfig study_for_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v);

/// Simulates one sampled parameter set; never throws for a numerical or design failure
/// (the result's status and message say what happened).
SimulationResult simulate_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v);

/// Metrics of sample values v; `message` receives the failure reason (empty when ok).
SampleMetrics evaluate_sample(const StudyConfig& study, const std::array<double, kNumSampled>& v,
                              std::string& message);

} // namespace bipedmc
