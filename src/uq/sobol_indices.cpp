#include "uq/sobol_indices.hpp"
#include "base/splitmix64.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <boost/random/sobol.hpp>

namespace bipedmc::sensitivity {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Empirical quantile of sorted values, order statistic ceil(p n) (as stats::quantile).
double order_quantile(const std::vector<double>& sorted, double p) {
  const double r = std::ceil(p * static_cast<double>(sorted.size()) - 1e-9);
  const size_t k = static_cast<size_t>(std::clamp(r, 1.0, static_cast<double>(sorted.size())));
  return sorted[k - 1];
}

/// The estimators on the rows `rows` (indices into 0..n), written to first/total.
void estimate(const std::vector<double>& f, long n, int d, const std::vector<long>& rows, double& mean,
              double& variance, double* first, double* total) {
  const auto at = [&](int block, long j) { return f[static_cast<size_t>(block * n + j)]; };
  const double m = static_cast<double>(rows.size());
  double sum = 0.0;
  for (long j : rows)
    sum += at(0, j) + at(1, j);
  mean = sum / (2.0 * m);
  double ss = 0.0;
  for (long j : rows)
    ss += (at(0, j) - mean) * (at(0, j) - mean) + (at(1, j) - mean) * (at(1, j) - mean);
  variance = ss / (2.0 * m);
  for (int i = 0; i < d; ++i) {
    double s = 0.0, t = 0.0;
    for (long j : rows) {
      const double fa = at(0, j), fb = at(1, j), fab = at(2 + i, j);
      s += (fb - mean) * (fab - fa); // centred: the same expectation, less variance
      t += (fa - fab) * (fa - fab);
    }
    first[i] = variance > 0.0 ? s / m / variance : std::numeric_limits<double>::quiet_NaN();
    total[i] = variance > 0.0 ? t / (2.0 * m) / variance : std::numeric_limits<double>::quiet_NaN();
  }
}

} // namespace

void SaltelliBase::point(int block, long j, double* out) const {
  if (block < 0 || block > d + 1 || j < 0 || j >= n) throw std::out_of_range("SaltelliBase::point");
  const double* ra = &a[static_cast<size_t>(j * d)];
  const double* rb = &b[static_cast<size_t>(j * d)];
  for (int k = 0; k < d; ++k)
    out[k] = block == 1 ? rb[k] : ra[k];
  if (block >= 2) out[block - 2] = rb[block - 2];
}

SaltelliBase saltelli_base(long n, int d) {
  if (n < 2 || d < 1 || 2 * d > 3667)
    throw std::invalid_argument("saltelli_base: need N >= 2, 1 <= d <= 1833");
  using Engine = boost::random::sobol;
  static_assert(std::is_same_v<Engine::result_type, std::uint64_t> ||
                    std::numeric_limits<Engine::result_type>::digits == 64,
                "64-bit Sobol' outputs expected");
  Engine engine(static_cast<std::size_t>(2 * d));
  engine.seed(0); // Boost.Random: vector 0 is (1/2, ..., 1/2), the origin is not part of it
  SaltelliBase base;
  base.n = n;
  base.d = d;
  base.a.resize(static_cast<size_t>(n * d));
  base.b.resize(static_cast<size_t>(n * d));
  for (long j = 0; j < n; ++j) {
    for (int k = 0; k < 2 * d; ++k) {
      const double u = static_cast<double>(static_cast<std::uint64_t>(engine()) >> 11) * 0x1.0p-53;
      (k < d ? base.a[static_cast<size_t>(j * d + k)] : base.b[static_cast<size_t>(j * d + k - d)]) = u;
    }
  }
  return base;
}

SobolIndices sobol_indices(const std::vector<double>& values, long n, int d, int resamples, double level,
                           std::uint64_t seed) {
  if (n < 2 || d < 1 || values.size() != static_cast<size_t>(n * (d + 2)))
    throw std::invalid_argument("sobol_indices: expected N (d + 2) values");
  if (resamples < 1) throw std::invalid_argument("sobol_indices: resamples < 1");
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("sobol_indices: level outside (0, 1)");
  for (double v : values)
    if (!std::isfinite(v)) throw std::invalid_argument("sobol_indices: non-finite value");
  SobolIndices r;
  r.n = n;
  r.d = d;
  r.level = level;
  r.resamples = resamples;
  r.first.resize(static_cast<size_t>(d));
  r.total.resize(static_cast<size_t>(d));
  std::vector<long> rows(static_cast<size_t>(n));
  for (long j = 0; j < n; ++j)
    rows[static_cast<size_t>(j)] = j;
  estimate(values, n, d, rows, r.mean, r.variance, r.first.data(), r.total.data());
  std::vector<std::vector<double>> bs(static_cast<size_t>(d)), bt(static_cast<size_t>(d));
  std::vector<double> s(static_cast<size_t>(d)), t(static_cast<size_t>(d));
  SplitMix64 rng(seed); // the bootstrap's generator
  for (int b = 0; b < resamples; ++b) {
    for (long& j : rows)
      j = std::min(n - 1, static_cast<long>(rng.uniform() * static_cast<double>(n)));
    double mean = 0.0, variance = 0.0;
    estimate(values, n, d, rows, mean, variance, s.data(), t.data());
    for (int i = 0; i < d; ++i)
      bs[static_cast<size_t>(i)].push_back(s[static_cast<size_t>(i)]),
          bt[static_cast<size_t>(i)].push_back(t[static_cast<size_t>(i)]);
  }
  for (int i = 0; i < d; ++i) {
    for (auto* v : {&bs[static_cast<size_t>(i)], &bt[static_cast<size_t>(i)]})
      std::sort(v->begin(), v->end(),
                [](double x, double y) { return x < y || (std::isnan(y) && !std::isnan(x)); });
    r.first_lo.push_back(order_quantile(bs[static_cast<size_t>(i)], (1.0 - level) / 2.0));
    r.first_hi.push_back(order_quantile(bs[static_cast<size_t>(i)], (1.0 + level) / 2.0));
    r.total_lo.push_back(order_quantile(bt[static_cast<size_t>(i)], (1.0 - level) / 2.0));
    r.total_hi.push_back(order_quantile(bt[static_cast<size_t>(i)], (1.0 + level) / 2.0));
  }
  return r;
}

double ishigami(const double* u, double a, double b) {
  const double x1 = kPi * (2.0 * u[0] - 1.0), x2 = kPi * (2.0 * u[1] - 1.0), x3 = kPi * (2.0 * u[2] - 1.0);
  const double s2 = std::sin(x2);
  return std::sin(x1) + a * s2 * s2 + b * x3 * x3 * x3 * x3 * std::sin(x1);
}

void ishigami_indices(double a, double b, double first[3], double total[3]) {
  const double pi4 = std::pow(kPi, 4), pi8 = pi4 * pi4;
  const double v = a * a / 8.0 + b * pi4 / 5.0 + b * b * pi8 / 18.0 + 0.5;
  const double v1 = 0.5 * (1.0 + b * pi4 / 5.0) * (1.0 + b * pi4 / 5.0), v2 = a * a / 8.0;
  const double v13 = b * b * pi8 * (1.0 / 18.0 - 1.0 / 50.0);
  first[0] = v1 / v, first[1] = v2 / v, first[2] = 0.0;
  total[0] = (v1 + v13) / v, total[1] = v2 / v, total[2] = v13 / v;
}

double g_function(const double* u, const std::vector<double>& a) {
  double f = 1.0;
  for (size_t i = 0; i < a.size(); ++i)
    f *= (std::abs(4.0 * u[i] - 2.0) + a[i]) / (1.0 + a[i]);
  return f;
}

void g_function_indices(const std::vector<double>& a, std::vector<double>& first,
                        std::vector<double>& total) {
  std::vector<double> vi;
  double prod = 1.0;
  for (double ai : a) {
    vi.push_back(1.0 / (3.0 * (1.0 + ai) * (1.0 + ai)));
    prod *= 1.0 + vi.back();
  }
  const double v = prod - 1.0;
  first.clear();
  total.clear();
  for (double x : vi) {
    first.push_back(x / v);
    total.push_back(x * (prod / (1.0 + x)) / v);
  }
}

} // namespace bipedmc::sensitivity
