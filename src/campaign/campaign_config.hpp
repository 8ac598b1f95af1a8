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

/// [campaign] of a study file.
template <class Archive> void describe(Archive& a, CampaignConfig& c) {
  a.field("samples", c.samples,
          {"", "N, replaced by the (epsilon, delta) bound when target_epsilon is given", range::kPositive});
  a.both_or_neither("target_epsilon", c.target_epsilon, "target_delta", c.target_delta,
                    {"1", "probabilistic worst case P(metric > max) <= epsilon with confidence 1 - delta",
                     range::kOpenUnit, 0.0});
  a.field("seed", c.seed, {"", "seed of every random stream of the campaign", range::kNonNegative});
  a.choice("design", c.design, kSamplingDesignChoices, {"", "sampling design over the uncertainty box"});
  a.field("threads", c.threads, {"", "OpenMP threads, 0: all cores", range::kNonNegative});
  a.field("block", c.block, {"", "samples per block written to disk at once", range::kPositive});
  a.field("mu_limit", c.mu_limit,
          {"1", "friction coefficient the report counts exceedances of", range::kPositive});
  a.field("worst_case_starts", c.worst_case_starts,
          {"", "worst samples the worst-case search starts from", range::kNonNegative});
  a.field("worst_case_evaluations", c.worst_case_evaluations,
          {"", "simulations per start of the worst-case search", range::kNonNegative});
}

} // namespace bipedmc
