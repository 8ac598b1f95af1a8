#include "uq/subset_simulation.hpp"
#include "base/splitmix64.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace bipedmc::uq {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// SplitMix64 stream with standard normal variates (Box-Muller, both values used).
class Stream {
public:
  Stream(std::uint64_t seed, std::uint64_t level, std::uint64_t chain)
      : rng_(seed ^ (0xD1B54A32D192ED03ULL * (level + 1)) ^ (0x8CB92BA72F3D8DD7ULL * (chain + 1))) {
    rng_.next(), rng_.next(); // decorrelate nearby keys
  }
  double uniform() { return rng_.uniform(); }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform(), u2 = uniform(); // u1 in (0, 1]
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * kPi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * kPi * u2);
  }

private:
  SplitMix64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

void check(const std::vector<double>& y) {
  for (double v : y)
    if (std::isnan(v)) throw std::runtime_error("subset_simulation: an evaluation is NaN");
}

} // namespace

SubsetResult subset_simulation(int d, double y_fail, const BatchEvaluate& evaluate, const SubsetOptions& o) {
  if (d < 1) throw std::invalid_argument("subset_simulation: d < 1");
  if (!(o.p0 > 0.0 && o.p0 < 1.0)) throw std::invalid_argument("subset_simulation: p0 outside (0, 1)");
  const double nc_real = static_cast<double>(o.n) * o.p0, ns_real = 1.0 / o.p0;
  const long nc = std::lround(nc_real), ns = std::lround(ns_real);
  if (nc < 1 || std::abs(nc_real - static_cast<double>(nc)) > 1e-9 ||
      std::abs(ns_real - static_cast<double>(ns)) > 1e-9 || nc * ns != o.n)
    throw std::invalid_argument("subset_simulation: N p0 and 1 / p0 must be integers");
  if (!(o.proposal > 0.0)) throw std::invalid_argument("subset_simulation: proposal must be > 0");
  const size_t ud = static_cast<size_t>(d), n = static_cast<size_t>(o.n);
  SubsetResult r;
  // Level 0: N independent standard normal points, one stream per sample.
  std::vector<double> x(n * ud), y;
  for (size_t i = 0; i < n; ++i) {
    Stream s(o.seed, 0, i);
    for (size_t k = 0; k < ud; ++k)
      x[i * ud + k] = s.normal();
  }
  evaluate(x, y);
  check(y);
  r.evaluations = o.n;
  r.levels = 1;
  double p = 1.0, cv2 = 0.0;
  for (int level = 0;; ++level) {
    // The threshold of the next level.
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return y[a] > y[b]; });
    const double b = 0.5 * (y[order[static_cast<size_t>(nc) - 1]] + y[order[static_cast<size_t>(nc)]]);
    // Indicator I = Y >= threshold of this level's samples, for the CV (chains of length ns
    // stored contiguously for chain levels).
    const double t = std::min(b, y_fail);
    const bool last = b >= y_fail || r.levels >= o.max_levels;
    long hits = 0;
    for (double v : y)
      hits += v >= (last ? y_fail : t);
    const double pj = last ? static_cast<double>(hits) / static_cast<double>(n) : o.p0;
    // delta_j^2 = (1 - P_j) / (P_j N) (1 + gamma_j).
    double gamma = 0.0;
    if (level > 0 && pj > 0.0 && pj < 1.0) {
      const double r0 = pj * (1.0 - pj);
      for (long k = 1; k < ns; ++k) {
        double sum = 0.0;
        for (long c = 0; c < nc; ++c)
          for (long i = 0; i + k < ns; ++i) {
            const double a = y[static_cast<size_t>(c * ns + i)], bb = y[static_cast<size_t>(c * ns + i + k)];
            const double th = last ? y_fail : t;
            sum += (a >= th) && (bb >= th);
          }
        const double rk = sum / static_cast<double>(o.n - k * nc) - pj * pj;
        gamma += 2.0 * (1.0 - static_cast<double>(k * nc) / static_cast<double>(o.n)) * rk / r0;
      }
    }
    const double d2 = pj > 0.0 ? (1.0 - pj) / (pj * static_cast<double>(o.n)) * (1.0 + gamma) : 0.0;
    r.level_cv.push_back(std::sqrt(d2));
    cv2 += d2;
    if (last) {
      p *= pj;
      r.thresholds.push_back(y_fail);
      r.converged = b >= y_fail;
      break;
    }
    p *= o.p0;
    r.thresholds.push_back(b);
    // Seeds: the nc largest; chains of length ns by modified Metropolis, one step for every
    // chain at a time (a batch of nc candidate points).
    std::vector<double> nx(n * ud), ny(n);
    std::vector<Stream> streams;
    for (long c = 0; c < nc; ++c) {
      const size_t seed = order[static_cast<size_t>(c)];
      std::copy_n(&x[seed * ud], ud, &nx[static_cast<size_t>(c * ns) * ud]);
      ny[static_cast<size_t>(c * ns)] = y[seed];
      streams.emplace_back(o.seed, static_cast<std::uint64_t>(level + 1), static_cast<std::uint64_t>(c));
    }
    long proposed = 0, accepted = 0;
    std::vector<double> cand(static_cast<size_t>(nc) * ud), cy;
    for (long step = 1; step < ns; ++step) {
      for (long c = 0; c < nc; ++c) {
        Stream& s = streams[static_cast<size_t>(c)];
        const double* cur = &nx[static_cast<size_t>(c * ns + step - 1) * ud];
        double* xi = &cand[static_cast<size_t>(c) * ud];
        for (size_t k = 0; k < ud; ++k) {
          const double z = cur[k] + o.proposal * s.normal();
          // phi(z) / phi(x) = exp((x^2 - z^2) / 2)
          xi[k] = s.uniform() < std::exp(0.5 * (cur[k] * cur[k] - z * z)) ? z : cur[k];
        }
      }
      evaluate(cand, cy);
      check(cy);
      r.evaluations += nc;
      for (long c = 0; c < nc; ++c) {
        const size_t to = static_cast<size_t>(c * ns + step), from = to - 1;
        ++proposed;
        if (cy[static_cast<size_t>(c)] >= b) {
          ++accepted;
          std::copy_n(&cand[static_cast<size_t>(c) * ud], ud, &nx[to * ud]);
          ny[to] = cy[static_cast<size_t>(c)];
        } else {
          std::copy_n(&nx[from * ud], ud, &nx[to * ud]);
          ny[to] = ny[from];
        }
      }
    }
    r.acceptance.push_back(static_cast<double>(accepted) / static_cast<double>(proposed));
    x.swap(nx);
    y.swap(ny);
    ++r.levels;
  }
  r.probability = p;
  r.cv = std::sqrt(cv2);
  return r;
}

} // namespace bipedmc::uq
