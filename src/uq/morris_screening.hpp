// Morris screening (Morris 1991; Campolongo, Cariboni, Saltelli 2007): elementary effects on a
// p-level grid of [0, 1]^d, a cheap first look at which inputs matter.
//
// r trajectories of d + 1 points each (cost r (d + 1) evaluations).  Levels k / (p - 1),
// k = 0..p-1, p even, step Delta = p / (2 (p - 1)).  A trajectory starts at a random grid point
// x*; the coordinates are moved one at a time in a random order, each by +Delta when
// x*_i < 1/2 and by -Delta otherwise (with p even exactly one of the two stays on the grid, so
// every level is equally likely as a start and every move is on the grid).  The elementary
// effect of input i on trajectory t is EE_i = (f(x + s Delta e_i) - f(x)) / (s Delta), s = +-1,
// per unit of the input's range.  Summaries over the r trajectories:
//   mu*    = mean |EE_i|   (overall influence; the ranking measure, Campolongo 2007)
//   mu     = mean EE_i     (mu* >> |mu|: effects of both signs, non-monotone)
//   sigma  = standard deviation of EE_i (n - 1): non-linear or interacting input.
#pragma once

#include <cstdint>
#include <vector>

namespace bipedmc::sensitivity {

struct MorrisDesign {
  int r = 0, d = 0, levels = 4;
  std::vector<double> points; ///< r (d + 1) points, row-major (r (d + 1)) x d
  std::vector<int> order;     ///< per trajectory the input moved at step 1..d, r x d
  std::vector<double> step;   ///< per trajectory and input the signed step s Delta, r x d
  long evaluations() const { return static_cast<long>(r) * (d + 1); }
};

/// r trajectories in [0, 1]^d on `levels` levels (even, >= 2), deterministic from seed.
/// Throws std::invalid_argument for r < 2, d < 1 or an odd or too small number of levels.
MorrisDesign morris_design(int r, int d, int levels = 4, std::uint64_t seed = 1);

struct MorrisResult {
  std::vector<double> mu_star, mu, sigma; ///< per input
};

/// The summaries from values[k] = f(points row k), r (d + 1) values.  Throws
/// std::invalid_argument for a wrong size or a non-finite value.
MorrisResult morris_effects(const MorrisDesign& design, const std::vector<double>& values);

} // namespace bipedmc::sensitivity
