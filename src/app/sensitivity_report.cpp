// The Markdown report of a sensitivity analysis (app/sensitivity_analysis.hpp): per headline the
// Sobol' ranking beside the PRCC ranking, and where and why the two disagree.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "app/sensitivity_analysis.hpp"
#include "report/headline.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

namespace {

/// Indices of v by decreasing value (NaN last), ties by index.
std::vector<int> ranking(const std::vector<double>& v) {
  std::vector<int> r(v.size());
  for (size_t k = 0; k < r.size(); ++k)
    r[k] = static_cast<int>(k);
  std::stable_sort(r.begin(), r.end(), [&](int a, int b) {
    const double x = v[static_cast<size_t>(a)], y = v[static_cast<size_t>(b)];
    return std::isnan(y) ? !std::isnan(x) : x > y;
  });
  return r;
}

std::string fixed(double v, int digits = 3) {
  if (std::isnan(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

constexpr int kTop = 5;               ///< rankings compared over their first kTop coordinates
constexpr double kInteraction = 0.05; ///< ST's lower bound - S above this: an interacting coordinate
constexpr double kInfluential = 0.05; ///< ST above this: influential
constexpr double kMonotone = 0.2;     ///< |PRCC| below this for an influential one: non-monotone

} // namespace

std::string sensitivity_markdown(const SensitivityAnalysis& a) {
  const StudyConfig& study = a.study;
  const sensitivity::SaltelliBase& base = a.base;
  const sensitivity::MorrisDesign* morris = a.morris.get();
  const std::vector<SensitivityMetric>& results = a.metrics;
  const long failed = a.failed;
  const double wall = a.wall_time;
  std::ostringstream md;
  const int d = a.d();
  md << "# Sensitivity of " << study.name << " (`" << study.source_path << "`)\n\n"
     << "Box: " << to_string(study.uncertainty.mode) << ", " << to_string(study.uncertainty.side)
     << ", d = " << d << " active coordinates, " << distribution_summary(study.uncertainty)
     << ".  Sobol' indices by Saltelli's design, N = " << base.n << ": N (d + 2) = " << base.evaluations()
     << " simulations; ";
  if (morris)
    md << "Morris screening, R = " << morris->r << " trajectories on " << morris->levels
       << " levels: R (d + 1) = " << morris->evaluations() << " simulations; ";
  md << "PRCC over the 2N = " << 2 * base.n << " independent points of A and B.  " << failed
     << " evaluations without a value; " << fixed(wall, 1) << " s.\n\n"
     << "S = first-order index (Saltelli 2010), ST = total index (Jansen 1999), "
     << 100 * results[0].sobol.level << " % percentile-bootstrap intervals (" << a.options.bootstrap
     << " resamples of the N rows); mu* of Morris in the metric's unit per full range of the coordinate"
     << (a.uniform_independent ? "" : " (of its probability: Morris moves u, mapped by the marginal)")
     << ".  "
     << "Rankings by ST and by |PRCC|; they disagree where a coordinate is non-monotone (ST >= "
     << kInfluential << ", |PRCC| < " << kMonotone << ") or interacts (ST - S > " << kInteraction
     << " with ST's lower bound), the two ways a rank-regression measure misses variance.\n\n";
  for (size_t h = 0; h < kHeadlines.size(); ++h) {
    const SensitivityMetric& r = results[h];
    md << "## " << kHeadlines[h].name << " [" << kHeadlines[h].units << "]\n\n";
    if (!r.estimated) {
      md << "Not estimated: " << r.note << ".\n\n";
      continue;
    }
    const sensitivity::SobolIndices& s = r.sobol;
    md << "Mean " << s.mean << ", variance " << s.variance << " (" << kHeadlines[h].units << ")^2.\n\n";
    std::vector<double> abs_prcc(r.prcc.size());
    for (size_t k = 0; k < r.prcc.size(); ++k)
      abs_prcc[k] = std::abs(r.prcc[k]);
    const std::vector<int> by_st = ranking(s.total), by_prcc = ranking(abs_prcc);
    std::vector<int> prcc_rank(static_cast<size_t>(d)), morris_rank(static_cast<size_t>(d), -1);
    for (int k = 0; k < d; ++k)
      prcc_rank[static_cast<size_t>(by_prcc[static_cast<size_t>(k)])] = k + 1;
    if (r.morris_estimated) {
      const std::vector<int> by_mu = ranking(r.morris.mu_star);
      for (int k = 0; k < d; ++k)
        morris_rank[static_cast<size_t>(by_mu[static_cast<size_t>(k)])] = k + 1;
    }
    md << "| rank (ST) | coordinate | S [CI] | ST [CI] | ST - S | PRCC | rank (PRCC) |"
       << (r.morris_estimated ? " mu* | sigma | rank (mu*) |" : "") << "\n|---|---|---|---|---|---|---|"
       << (r.morris_estimated ? "---|---|---|" : "") << "\n";
    for (int k = 0; k < d; ++k) {
      const size_t i = static_cast<size_t>(by_st[static_cast<size_t>(k)]);
      md << "| " << k + 1 << " | " << kSampledNames[static_cast<size_t>(a.active[i])] << " | "
         << fixed(s.first[i]) << " [" << fixed(s.first_lo[i]) << ", " << fixed(s.first_hi[i]) << "] | "
         << fixed(s.total[i]) << " [" << fixed(s.total_lo[i]) << ", " << fixed(s.total_hi[i]) << "] | "
         << fixed(s.total[i] - s.first[i]) << " | " << fixed(r.prcc[i]) << " | " << prcc_rank[i] << " |";
      if (r.morris_estimated)
        md << " " << std::setprecision(3) << r.morris.mu_star[i] << " | " << r.morris.sigma[i] << " | "
           << morris_rank[i] << " |";
      md << "\n";
    }
    double sum_s = 0.0;
    for (double v : s.first)
      sum_s += v;
    md << "\nsum S = " << fixed(sum_s) << " (1 - sum S: the share of interactions).  ";
    // Disagreements between the two rankings over their first kTop coordinates.
    std::vector<std::string> notes;
    for (int k = 0; k < std::min(kTop, d); ++k) {
      const size_t i = static_cast<size_t>(by_st[static_cast<size_t>(k)]);
      const std::string name = kSampledNames[static_cast<size_t>(a.active[i])];
      if (prcc_rank[i] > kTop)
        notes.push_back(name + " is #" + std::to_string(k + 1) + " by ST but #" +
                        std::to_string(prcc_rank[i]) + " by |PRCC|");
      if (s.total[i] >= kInfluential && std::abs(r.prcc[i]) < kMonotone)
        notes.push_back(name + " is influential (ST = " + fixed(s.total[i]) +
                        ") with |PRCC| = " + fixed(std::abs(r.prcc[i])) + ": non-monotone");
    }
    for (int k = 0; k < std::min(kTop, d); ++k) {
      const size_t i = static_cast<size_t>(by_prcc[static_cast<size_t>(k)]);
      const int st_rank =
          static_cast<int>(std::find(by_st.begin(), by_st.end(), static_cast<int>(i)) - by_st.begin()) + 1;
      if (st_rank > kTop)
        notes.push_back(std::string(kSampledNames[static_cast<size_t>(a.active[i])]) + " is #" +
                        std::to_string(k + 1) + " by |PRCC| but #" + std::to_string(st_rank) +
                        " by ST (ST = " + fixed(s.total[i]) + ")");
    }
    for (int i = 0; i < d; ++i)
      if (s.total_lo[static_cast<size_t>(i)] - s.first[static_cast<size_t>(i)] > kInteraction)
        notes.push_back(std::string(kSampledNames[static_cast<size_t>(a.active[static_cast<size_t>(i)])]) +
                        " interacts (ST - S = " +
                        fixed(s.total[static_cast<size_t>(i)] - s.first[static_cast<size_t>(i)]) + ")");
    if (notes.empty())
      md << "Sobol' and PRCC agree on the first " << kTop << " coordinates; no interaction above "
         << kInteraction << ".\n\n";
    else {
      md << "Where Sobol' and PRCC disagree:\n\n";
      for (const std::string& n : notes)
        md << "- " << n << "\n";
      md << "\n";
    }
  }
  return md.str();
}

} // namespace bipedmc
