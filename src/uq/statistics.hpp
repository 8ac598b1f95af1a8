// Statistics of the robustness report: empirical quantiles with distribution-free confidence
// intervals, exact binomial intervals, the probabilistic worst case of N samples and rank
// correlations (Spearman, PRCC).  Everything is deterministic; formulas in README.md.
#pragma once

#include <vector>

#include <Eigen/Dense>

namespace bipedmc::stats {

/// Sorted copy of the finite values (NaN dropped; +inf kept, it sorts last; -inf, which no
/// metric produces, is kept too and sorts first).
std::vector<double> sorted_finite_or_inf(const std::vector<double>& x);

/// Empirical p-quantile as the order statistic X_(r) with r = ceil(p n) (1-based), n >= 1.
/// A product p n within a few ulps of an integer counts as that integer (0.07 * 100 -> rank 7).
/// Throws std::invalid_argument for an empty or unsorted `sorted`, or p outside (0, 1).
double quantile(const std::vector<double>& sorted, double p);

struct QuantileEstimate {
  double p;
  double value;    ///< quantile(sorted, p)
  double lo;       ///< X_(lo_rank)
  double hi;       ///< X_(hi_rank)
  long lo_rank;    ///< 1-based
  long hi_rank;    ///< 1-based
  double coverage; ///< exact P(X_(lo_rank) <= q_p <= X_(hi_rank)) for a continuous F
  bool bounded;    ///< coverage >= level
};

/// Distribution-free confidence interval for the p-quantile from order statistics: ranks l < u
/// (1-based) chosen (as symmetric as possible around the point rank) so that
/// P(X_(l) <= q_p <= X_(u)) = F_B(u-1) - F_B(l-1) >= level with B ~ Binomial(n, p); coverage is
/// that exact probability. When n is too small for the requested level, the interval uses
/// rank n (or 1) as far as it goes, coverage says what is achieved and bounded = false.
///
/// "Symmetric" is measured from the continuous rank c = (n + 1) p of q_p (E F(X_(k)) = k/(n+1);
/// c lies within one rank of the point rank): ranks are added in order of their distance to c,
/// two equidistant ranks together, until the coverage reaches the level.  For the median this is
/// the classical (X_(k), X_(n+1-k)), e.g. (40, 61) for n = 100.  The interval is minimal along
/// that order (without its last step it misses the level) but not always the shortest: when
/// the last step added two ranks, dropping one of them may keep the level (n = 100, p = 0.5:
/// (41, 61) has 0.954).  n = 1 gives lo_rank = hi_rank = 1, coverage 0, bounded = false.
/// Throws std::invalid_argument as quantile() does, or for level outside (0, 1).
QuantileEstimate quantile_with_ci(const std::vector<double>& sorted, double p, double level = 0.95);

struct Proportion {
  long k;
  long n;
  double estimate; ///< k / n
  double lo;
  double hi;
  double level;
};

/// Exact Clopper–Pearson interval for a binomial proportion k/n (two-sided, level 0.95
/// default) via the beta quantile (boost::math::ibeta_inv or beta_distribution); lo = 0 when k = 0, hi = 1
/// when k = n.  Throws std::invalid_argument for n < 1, k < 0, k > n or level outside (0, 1).
Proportion clopper_pearson(long k, long n, double level = 0.95);

/// Probabilistic worst case that N samples support: with confidence 1 - delta, the probability
/// that a new sample exceeds the sampled maximum is at most epsilon = 1 - delta^(1/N).
/// Throws std::invalid_argument for n < 1 or delta outside (0, 1).
double worst_case_epsilon(long n, double delta);

/// Mid-ranks (ties get the average rank), 1-based.  +-inf are ordinary values; throws
/// std::invalid_argument for a NaN.
std::vector<double> ranks(const std::vector<double>& x);

/// Spearman rank correlation (Pearson correlation of mid-ranks); NaN if a side is constant.
/// Throws std::invalid_argument for empty or differently sized inputs (or a NaN, see ranks()).
double spearman(const std::vector<double>& x, const std::vector<double>& y);

/// Partial rank correlation coefficients of each column of X (n x k) with y: rank-transform
/// every column and y, regress out the other k-1 columns (least squares with intercept: the
/// ranks are centred and the normal equations solved by Eigen's LDLT), correlate the residuals.
/// A coefficient is NaN when one of its residuals vanishes (below 1e-10 of its centred ranked
/// column), i.e. when that column or y is a linear function of the other columns' ranks: a
/// constant or duplicated column, a monotone transform of y, too few rows.  k = 1 gives
/// spearman().  Throws std::invalid_argument for n = 0, k = 0, y.size() != n (or a NaN, see
/// ranks()).
Eigen::VectorXd prcc(const Eigen::MatrixXd& X, const Eigen::VectorXd& y);

/// The same from the ranks: spearman(x, y) = spearman_of_ranks(ranks(x), ranks(y)) and
/// prcc(X, y) = prcc_of_ranks(R) with R = [ranks of every column of X, ranks(y)] (n x (k + 1)),
/// bit for bit.  For many correlations over the same columns, rank each column once.
double spearman_of_ranks(const Eigen::VectorXd& rx, const Eigen::VectorXd& ry);
Eigen::VectorXd prcc_of_ranks(Eigen::MatrixXd R);

} // namespace bipedmc::stats
