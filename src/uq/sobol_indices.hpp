// Variance-based sensitivity: Sobol' first-order and total indices by Saltelli's design.
//
// For Y = f(X), X uniform on [0,1)^d with independent coordinates, and V = Var Y:
//   first-order  S_i  = Var(E[Y | X_i]) / V           (the share of V explained by X_i alone)
//   total        ST_i = E[Var(Y | X_~i)] / V          (every term X_i takes part in, interactions
//                                                      included); ST_i >= S_i, ST_i - S_i is
//                                                      the interaction share of X_i.
// Design (Saltelli 2002; Saltelli et al. 2010): two N x d matrices A, B of independent points,
// and for each i the matrix A_B^(i) = A with column i taken from B.  f is evaluated on the
// N (d + 2) rows of A, B and the d matrices A_B^(i): cost N (d + 2) evaluations.  Estimators
// (Saltelli et al. 2010, Table 2, b and f):
//   V    = variance of the 2N values f(A), f(B)
//   S_i  = (1/N) sum_j (f(B)_j - m) (f(A_B^(i))_j - f(A)_j) / V    (Saltelli 2010, centred)
// with m the mean of the 2N values: subtracting m changes the estimate by m times the mean of
// f(A_B^(i)) - f(A), whose expectation is 0, and removes the mean's contribution to the
// estimator's variance (which dominates when the mean is large against the spread, as for
// mu_required).
//   ST_i = (1/2N) sum_j (f(A)_j - f(A_B^(i))_j)^2 / V               (Jansen 1999)
// Confidence intervals: percentile bootstrap over the N rows (a row j carries f(A)_j, f(B)_j
// and every f(A_B^(i))_j), as SALib's sobol.analyze.
// A and B come from the Sobol' sequence of dimension 2d (Boost.Random, points 1..N, the
// origin skipped): the first d coordinates form A, the last d form B, as SALib's
// saltelli.sample without second-order terms.
#pragma once

#include <cstdint>
#include <vector>

namespace bipedmc::sensitivity {

/// The base matrices of Saltelli's design, row-major N x d each, in [0, 1).
struct SaltelliBase {
  long n = 0;
  int d = 0;
  std::vector<double> a, b;
  /// Row j of the evaluation block: block 0 = A, 1 = B, 2 + i = A_B^(i); written to out[0..d).
  void point(int block, long j, double* out) const;
  /// Number of evaluations N (d + 2).
  long evaluations() const { return n * (d + 2); }
};

/// A and B from the first N points after the origin of the 2d-dimensional Sobol' sequence.
/// Throws std::invalid_argument for n < 2, d < 1 or 2d beyond Boost's table (3667).
SaltelliBase saltelli_base(long n, int d);

struct SobolIndices {
  long n = 0;
  int d = 0;
  double mean = 0.0, variance = 0.0;                          ///< of the 2N values f(A), f(B)
  std::vector<double> first, total;                           ///< S_i, ST_i
  std::vector<double> first_lo, first_hi, total_lo, total_hi; ///< percentile-bootstrap intervals
  double level = 0.95;
  int resamples = 0;
};

/// The indices from the evaluations of a SaltelliBase: values[block * N + j] = f(point(block,
/// j)), N (d + 2) values.  resamples bootstrap resamples of the rows (deterministic: SplitMix64
/// of seed), intervals at `level`.  Variance 0 gives NaN indices.  Throws std::invalid_argument
/// for a wrong size, a non-finite value, resamples < 1 or level outside (0, 1).
SobolIndices sobol_indices(const std::vector<double>& values, long n, int d, int resamples = 500,
                           double level = 0.95, std::uint64_t seed = 1);

// Analytic test functions (Saltelli et al. 2008, "Global Sensitivity Analysis: The Primer").

/// Ishigami: f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on x in [-pi, pi]^3, x = pi (2u - 1).
double ishigami(const double* u, double a = 7.0, double b = 0.1);
/// Its indices: V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = (1 + b pi^4/5)^2 / 2,
/// V2 = a^2/8, V3 = 0, V13 = b^2 pi^8 (1/18 - 1/50); S_i = V_i / V, ST_1 = (V1 + V13) / V,
/// ST_2 = S_2, ST_3 = V13 / V.
void ishigami_indices(double a, double b, double first[3], double total[3]);

/// Sobol' g-function: f = prod_i (|4 u_i - 2| + a_i) / (1 + a_i) on [0, 1]^d.
double g_function(const double* u, const std::vector<double>& a);
/// Its indices: V_i = 1 / (3 (1 + a_i)^2), V = prod (1 + V_i) - 1, S_i = V_i / V,
/// ST_i = V_i prod_{j != i} (1 + V_j) / V.
void g_function_indices(const std::vector<double>& a, std::vector<double>& first, std::vector<double>& total);

} // namespace bipedmc::sensitivity
