// A point of a study's uncertainty box: what one simulation of a campaign, a search, a margin
// level or a synthesis scenario is (src/app/README.md, "Points").
#pragma once

#include <array>
#include <cstdint>

#include "uq/sampling.hpp"

namespace bipedmc {

/// A point of the study's box: its 26 sampled values, implementation factors (NaN: the
/// study's) and the index of its sensing-noise stream (campaign.seed, stream).  A campaign
/// sample i is Point::sample(sampler, i); a point that is no sample (a search's, a Sobol'
/// design's) is Point::free(v): the study's implementation, stream 0.
struct Point {
  std::array<double, kNumSampled> values{};
  FactorValues factors = no_factors();
  std::uint64_t stream = 0;

  static Point sample(const Sampler& sampler, long i) {
    return Point{sampler.sample(i), sampler.factor_values(i), static_cast<std::uint64_t>(i)};
  }
  static Point free(const std::array<double, kNumSampled>& v) { return Point{v, no_factors(), 0}; }
};

} // namespace bipedmc
