// Settings of a Monte Carlo campaign: how many samples, drawn how, on how many threads.
#pragma once

#include "uq/uncertainty_config.hpp"

namespace bipedmc {

/// How many samples, drawn how, and run on how many threads.
struct CampaignConfig {
  long samples = 1000;         ///< N; replaced by the (epsilon, delta) bound when target_epsilon > 0
  double target_epsilon = 0.0; ///< probabilistic worst case: P(metric > max) <= epsilon ...
  double target_delta = 0.0;   ///< ... with confidence 1 - delta; N >= ln(1/delta) / ln(1/(1 - epsilon))
  unsigned long long seed = 1; ///< seed of every random stream of the campaign
  SamplingDesign design = SamplingDesign::kRandom;
  int threads = 0;                  ///< 0: all cores
  int block = 128;                  ///< samples per block written to disk at once
  double mu_limit = 0.4;            ///< friction coefficient the report counts exceedances of
  int worst_case_starts = 3;        ///< k worst samples the worst-case search starts from
  int worst_case_evaluations = 200; ///< simulations per start of the worst-case search
};

} // namespace bipedmc
