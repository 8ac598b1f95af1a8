#include "uq/morris_screening.hpp"
#include "base/splitmix64.hpp"

#include <cmath>
#include <numeric>
#include <stdexcept>

namespace bipedmc::sensitivity {

namespace {} // namespace

MorrisDesign morris_design(int r, int d, int levels, std::uint64_t seed) {
  if (r < 2 || d < 1 || levels < 2 || levels % 2 != 0)
    throw std::invalid_argument("morris_design: need r >= 2, d >= 1 and an even number of levels >= 2");
  MorrisDesign m;
  m.r = r, m.d = d, m.levels = levels;
  const double delta = levels / (2.0 * (levels - 1));
  SplitMix64 rng(seed);
  std::vector<double> x(static_cast<size_t>(d));
  std::vector<int> perm(static_cast<size_t>(d));
  for (int t = 0; t < r; ++t) {
    for (int i = 0; i < d; ++i) {
      const int k = rng.below(levels);
      x[static_cast<size_t>(i)] = static_cast<double>(k) / (levels - 1);
      m.step.push_back(2 * k < levels ? delta : -delta);
    }
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = d - 1; i > 0; --i) // Fisher-Yates
      std::swap(perm[static_cast<size_t>(i)], perm[static_cast<size_t>(rng.below(i + 1))]);
    m.points.insert(m.points.end(), x.begin(), x.end());
    for (int s = 0; s < d; ++s) {
      const int i = perm[static_cast<size_t>(s)];
      m.order.push_back(i);
      x[static_cast<size_t>(i)] += m.step[static_cast<size_t>(t * d + i)];
      m.points.insert(m.points.end(), x.begin(), x.end());
    }
  }
  return m;
}

MorrisResult morris_effects(const MorrisDesign& m, const std::vector<double>& values) {
  if (values.size() != static_cast<size_t>(m.evaluations()))
    throw std::invalid_argument("morris_effects: expected r (d + 1) values");
  for (double v : values)
    if (!std::isfinite(v)) throw std::invalid_argument("morris_effects: non-finite value");
  const size_t d = static_cast<size_t>(m.d);
  MorrisResult out;
  out.mu_star.assign(d, 0.0);
  out.mu.assign(d, 0.0);
  out.sigma.assign(d, 0.0);
  std::vector<double> ee(static_cast<size_t>(m.r) * d);
  for (int t = 0; t < m.r; ++t) {
    const size_t base = static_cast<size_t>(t) * (d + 1);
    for (size_t s = 0; s < d; ++s) {
      const size_t i = static_cast<size_t>(m.order[static_cast<size_t>(t) * d + s]);
      const double e = (values[base + s + 1] - values[base + s]) / m.step[static_cast<size_t>(t) * d + i];
      ee[static_cast<size_t>(t) * d + i] = e;
    }
  }
  for (size_t i = 0; i < d; ++i) {
    for (int t = 0; t < m.r; ++t) {
      const double e = ee[static_cast<size_t>(t) * d + i];
      out.mu[i] += e / m.r;
      out.mu_star[i] += std::abs(e) / m.r;
    }
    double ss = 0.0;
    for (int t = 0; t < m.r; ++t) {
      const double e = ee[static_cast<size_t>(t) * d + i] - out.mu[i];
      ss += e * e;
    }
    out.sigma[i] = std::sqrt(ss / (m.r - 1));
  }
  return out;
}

} // namespace bipedmc::sensitivity
