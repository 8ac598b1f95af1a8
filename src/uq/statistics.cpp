#include "uq/statistics.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/special_functions/beta.hpp>

namespace bipedmc::stats {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A residual below this fraction of its centred ranked column is round-off of an exact fit.
constexpr double kResidualTol = 1e-10;

void require_open_unit(double value, const char* name) {
  if (!(value > 0.0 && value < 1.0))
    throw std::invalid_argument(std::string("stats: ") + name + " must lie in (0, 1), got " +
                                std::to_string(value));
}

void require_sample(const std::vector<double>& sorted) {
  if (sorted.empty()) throw std::invalid_argument("stats: sorted must not be empty (n = 0)");
  if (!std::is_sorted(sorted.begin(), sorted.end()))
    throw std::invalid_argument("stats: sorted must be sorted ascending");
}

// r = ceil(p n) in [1, n]; p n a few ulps above an integer counts as that integer.
long point_rank(long n, double p) {
  const double pn = p * static_cast<double>(n);
  auto r = static_cast<long>(std::ceil(pn));
  if (static_cast<double>(r - 1) >= pn * (1.0 - 4.0 * DBL_EPSILON)) --r;
  return std::clamp(r, 1L, n);
}

double pearson(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd da = a.array() - a.mean();
  const Eigen::VectorXd db = b.array() - b.mean();
  const double na = da.norm(), nb = db.norm();
  if (na == 0.0 || nb == 0.0) return kNaN;
  return std::clamp(da.dot(db) / (na * nb), -1.0, 1.0);
}

Eigen::VectorXd ranks_of(const double* x, Eigen::Index n) {
  const std::vector<double> r = ranks(std::vector<double>(x, x + n));
  return Eigen::Map<const Eigen::VectorXd>(r.data(), n);
}

} // namespace

std::vector<double> sorted_finite_or_inf(const std::vector<double>& x) {
  std::vector<double> out;
  out.reserve(x.size());
  std::copy_if(x.begin(), x.end(), std::back_inserter(out), [](double v) { return !std::isnan(v); });
  std::sort(out.begin(), out.end());
  return out;
}

double quantile(const std::vector<double>& sorted, double p) {
  require_sample(sorted);
  require_open_unit(p, "p");
  const long r = point_rank(static_cast<long>(sorted.size()), p);
  return sorted[static_cast<std::size_t>(r - 1)];
}

QuantileEstimate quantile_with_ci(const std::vector<double>& sorted, double p, double level) {
  const double value = quantile(sorted, p); // validates sorted and p
  require_open_unit(level, "level");
  const auto n = static_cast<long>(sorted.size());
  const boost::math::binomial_distribution<double> binomial(static_cast<double>(n), p);
  const auto cdf = [&](long k) {
    if (k < 0) return 0.0;
    if (k >= n) return 1.0;
    return boost::math::cdf(binomial, static_cast<double>(k));
  };

  // Grow [l, u] around c = (n + 1) p, always by the rank(s) nearest to c.
  const double c = static_cast<double>(n + 1) * p;
  const double tie_tol = 1e-12 * c;
  long l = std::clamp(static_cast<long>(std::floor(c)), 1L, n);
  long u = std::clamp(static_cast<long>(std::ceil(c)), 1L, n);
  double coverage = cdf(u - 1) - cdf(l - 1);
  while ((l == u || coverage < level) && (l > 1 || u < n)) {
    // (distance of l - 1) - (distance of u + 1) = (c - l + 1) - (u + 1 - c)
    const double diff = 2.0 * c - static_cast<double>(l + u);
    const bool step_l = l > 1 && (u == n || diff <= tie_tol);
    const bool step_u = u < n && (l == 1 || diff >= -tie_tol);
    l -= step_l ? 1 : 0;
    u += step_u ? 1 : 0;
    coverage = cdf(u - 1) - cdf(l - 1);
  }
  const bool bounded = l < u && coverage >= level;
  return {p,
          value,
          sorted[static_cast<std::size_t>(l - 1)],
          sorted[static_cast<std::size_t>(u - 1)],
          l,
          u,
          coverage,
          bounded};
}

Proportion clopper_pearson(long k, long n, double level) {
  if (n < 1) throw std::invalid_argument("stats: n must be >= 1, got " + std::to_string(n));
  if (k < 0 || k > n)
    throw std::invalid_argument("stats: k must lie in [0, n = " + std::to_string(n) + "], got " +
                                std::to_string(k));
  require_open_unit(level, "level");
  const double half_alpha = 0.5 * (1.0 - level);
  const auto kd = static_cast<double>(k), nd = static_cast<double>(n);
  // lo: P(X >= k | lo) = alpha/2, the alpha/2 quantile of Beta(k, n - k + 1);
  // hi: P(X <= k | hi) = alpha/2, the 1 - alpha/2 quantile of Beta(k + 1, n - k).
  const double lo = k == 0 ? 0.0 : boost::math::ibeta_inv(kd, nd - kd + 1.0, half_alpha);
  const double hi = k == n ? 1.0 : boost::math::ibetac_inv(kd + 1.0, nd - kd, half_alpha);
  return {k, n, kd / nd, lo, hi, level};
}

double worst_case_epsilon(long n, double delta) {
  if (n < 1) throw std::invalid_argument("stats: n must be >= 1, got " + std::to_string(n));
  require_open_unit(delta, "delta");
  return -std::expm1(std::log(delta) / static_cast<double>(n)); // 1 - delta^(1/n)
}

std::vector<double> ranks(const std::vector<double>& x) {
  if (std::any_of(x.begin(), x.end(), [](double v) { return std::isnan(v); }))
    throw std::invalid_argument("stats: x must not contain NaN");
  // (value, index) pairs sorted by value: the values travel with their indices, so the sort
  // reads contiguous memory.  The order inside a run of equal values does not matter: the run
  // gets one mid-rank.
  std::vector<std::pair<double, std::size_t>> order(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    order[i] = {x[i], i};
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> r(x.size());
  for (std::size_t first = 0; first < order.size();) {
    std::size_t last = first + 1; // one past the run of values equal to order[first].first
    while (last < order.size() && order[last].first == order[first].first)
      ++last;
    const double mid = 0.5 * static_cast<double>(first + 1 + last); // mean of ranks first+1 .. last
    for (std::size_t i = first; i < last; ++i)
      r[order[i].second] = mid;
    first = last;
  }
  return r;
}

double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.empty()) throw std::invalid_argument("stats: x must not be empty (n = 0)");
  if (y.size() != x.size())
    throw std::invalid_argument("stats: y has " + std::to_string(y.size()) + " values, x has " +
                                std::to_string(x.size()));
  const auto n = static_cast<Eigen::Index>(x.size());
  return pearson(ranks_of(x.data(), n), ranks_of(y.data(), n));
}

Eigen::VectorXd prcc(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  const Eigen::Index n = X.rows(), k = X.cols();
  if (n == 0 || k == 0) throw std::invalid_argument("stats: X must have rows and columns (n, k >= 1)");
  if (y.size() != n)
    throw std::invalid_argument("stats: y has " + std::to_string(y.size()) + " values, X has " +
                                std::to_string(n) + " rows");
  Eigen::MatrixXd R(n, k + 1); // ranked columns of X, then ranked y
  for (Eigen::Index j = 0; j < k; ++j)
    R.col(j) = ranks_of(X.col(j).data(), n);
  R.col(k) = ranks_of(y.data(), n);
  return prcc_of_ranks(std::move(R));
}

double spearman_of_ranks(const Eigen::VectorXd& rx, const Eigen::VectorXd& ry) {
  if (rx.size() == 0) throw std::invalid_argument("stats: x must not be empty (n = 0)");
  if (ry.size() != rx.size())
    throw std::invalid_argument("stats: y has " + std::to_string(ry.size()) + " values, x has " +
                                std::to_string(rx.size()));
  return pearson(rx, ry);
}

Eigen::VectorXd prcc_of_ranks(Eigen::MatrixXd R) {
  const Eigen::Index n = R.rows(), k = R.cols() - 1;
  if (n == 0 || k < 1) throw std::invalid_argument("stats: R must have rows and at least two columns");
  R.rowwise() -= R.colwise().mean(); // centred: the intercept drops out of every regression

  Eigen::VectorXd out(k);
  Eigen::MatrixXd Z(n, k - 1); // the other k - 1 columns
  Eigen::MatrixXd B(n, 2);     // the column and y, to be regressed on Z
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index i = 0, col = 0; i < k; ++i)
      if (i != j) Z.col(col++) = R.col(i);
    B << R.col(j), R.col(k);
    // Normal equations; LDLT zeroes the components of (near-)zero pivots, so collinear
    // columns of Z still give the least-squares residual.
    const Eigen::MatrixXd residual = B - Z * (Z.transpose() * Z).ldlt().solve(Z.transpose() * B);
    bool vanishes = false;
    for (int s = 0; s < 2; ++s)
      vanishes = vanishes || residual.col(s).norm() <= kResidualTol * B.col(s).norm();
    out[j] = vanishes ? kNaN : pearson(residual.col(0), residual.col(1));
  }
  return out;
}

} // namespace bipedmc::stats
