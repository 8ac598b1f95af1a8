// Subset simulation (Au & Beck 2001, "Estimation of small failure probabilities in high
// dimensions by subset simulation", Prob. Eng. Mech. 16) for P = P(Y(X) >= y_fail), X standard
// normal in R^d.
//
// Level 0: N independent samples.  At level j the intermediate threshold b_j is the value
// exceeded by N p0 of the level's samples (the mean of the (N p0)-th and (N p0 + 1)-th
// largest), so P(Y >= b_j | Y >= b_{j-1}) = p0 by construction; the N p0 samples above b_j
// seed N p0 Markov chains of length 1/p0 (the seed first) by the modified Metropolis algorithm:
// each coordinate's candidate xi_k = x_k + s e_k (e_k standard normal) is kept with probability
// min(1, phi(xi_k) / phi(x_k)), else x_k; the candidate point is accepted when Y(xi) >= b_j,
// else the chain repeats x.  The chains sample the standard normal conditioned on Y >= b_j.
// Once b_j >= y_fail: P = p0^j * (#{Y >= y_fail} / N) over the last level's samples.
//
// Coefficient of variation (Au & Beck 2001, eqs. 18-29): level 0 has
// delta_0^2 = (1 - P_0) / (P_0 N); a chain level has delta_j^2 = (1 - P_j) / (P_j N) (1 + gamma_j),
// gamma_j = 2 sum_{k=1}^{Ns-1} (1 - k Nc / N) rho_j(k), rho_j the lag-k correlation of the
// indicator along the Nc chains of length Ns.  Reported: delta = sqrt(sum_j delta_j^2), which
// neglects the correlation between levels (Au & Beck's approximation) and underestimates: on
// the linear limit state of tests/test_subset_simulation.cpp (P = 1e-5, d = 10, N = 500, 40
// runs) the mean estimate is 9.82e-6 and the runs' CV 0.82 against a mean reported 0.50.
//
// Cost: N + (levels - 1) N (1 - p0) evaluations.  Deterministic: the random numbers of chain c
// at level j come from their own SplitMix64 stream of (seed, j, c), and the evaluations are
// requested in batches (every chain's candidate of one step at once), so a caller that
// evaluates a batch on many threads writing slot i gets the same result on any thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace bipedmc::uq {

struct SubsetOptions {
  long n = 1000;         ///< samples per level; N p0 and 1/p0 must be integers
  double p0 = 0.1;       ///< conditional probability of each intermediate level
  int max_levels = 20;   ///< stop (and report the bound reached) after this many levels
  double proposal = 1.0; ///< s, standard deviation of the per-coordinate proposal
  std::uint64_t seed = 1;
};

struct SubsetResult {
  double probability = 0.0; ///< estimate of P(Y >= y_fail)
  double cv = 0.0;          ///< delta, see above
  int levels = 0;           ///< levels run (level 0 included)
  long evaluations = 0;
  bool converged = false;         ///< the last threshold reached y_fail
  std::vector<double> thresholds; ///< b_1, b_2, ... (intermediate), then y_fail
  std::vector<double> level_cv;   ///< delta_j per level
  std::vector<double> acceptance; ///< accepted candidate points / proposed, per chain level
};

/// Batch evaluation: points is m x d row-major, y receives m values (larger = closer to failure).
using BatchEvaluate = std::function<void(const std::vector<double>& points, std::vector<double>& y)>;

/// Estimates P(Y >= y_fail).  Throws std::invalid_argument for d < 1, N p0 or 1/p0 not an
/// integer >= 1, p0 outside (0, 1), a non-positive proposal; std::runtime_error when an
/// evaluation is NaN.
SubsetResult subset_simulation(int d, double y_fail, const BatchEvaluate& evaluate,
                               const SubsetOptions& options);

} // namespace bipedmc::uq
