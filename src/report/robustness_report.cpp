#include "report/robustness_report.hpp"

#include <boost/math/distributions/binomial.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "campaign/campaign_columns.hpp"
#include "campaign/campaign_data.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Headline value h of sample i; `column` is cols.metric(h.metric).
double value(const std::vector<double>& column, const Headline& h, long i) {
  return headline_value(h, &column[static_cast<size_t>(i * kMetrics[h.metric].cols)]);
}

/// The largest and smallest column of metric m in row i of a block.
double max_over(const CampaignData& d, Metric m, long i) {
  double v = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < kMetrics[m].cols; ++c)
    v = std::max(v, d.at(m, i, c));
  return v;
}
double min_over(const CampaignData& d, Metric m, long i) {
  double v = std::numeric_limits<double>::infinity();
  for (int c = 0; c < kMetrics[m].cols; ++c)
    v = std::min(v, d.at(m, i, c));
  return v;
}

/// The one-sided order-statistic bound N supports when the two-sided interval cannot reach
/// `level`: with B ~ Binomial(n, p), P(X_(l) <= q_p) = P(B >= l) and P(q_p <= X_(u)) =
/// P(B <= u - 1).  An upper quantile (p >= 1/2) gets the largest l with P(B >= l) >= level
/// (q_p >= X_(l)); a lower one the smallest u with P(B <= u - 1) >= level (q_p <= X_(u)).
/// Instead of an interval widened to [X_(1), X_(n)], whose far end says nothing at the level.
void one_sided_bound(const std::vector<double>& sorted, double level, QuantileRow& row) {
  const auto n = static_cast<long>(sorted.size());
  const boost::math::binomial_distribution<double> B(static_cast<double>(n), row.p);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (row.p >= 0.5) {
    for (long l = n; l >= 1; --l) {
      const double coverage = boost::math::cdf(boost::math::complement(B, static_cast<double>(l - 1)));
      if (coverage >= level) {
        row.lo = sorted[static_cast<size_t>(l - 1)], row.hi = kInf, row.coverage = coverage;
        row.one_sided = "lower";
        return;
      }
    }
  } else {
    for (long u = 1; u <= n; ++u) {
      const double coverage = boost::math::cdf(B, static_cast<double>(u - 1));
      if (coverage >= level) {
        row.lo = -kInf, row.hi = sorted[static_cast<size_t>(u - 1)], row.coverage = coverage;
        row.one_sided = "upper";
        return;
      }
    }
  }
}

/// The value a censored sample (a closed-loop failure) takes in the ranks and quantiles of a
/// headline: beyond every value, +inf for larger-is-worse, -inf for low-is-bad.
double censored_value(const Headline& h) {
  return h.larger_is_worse ? std::numeric_limits<double>::infinity()
                           : -std::numeric_limits<double>::infinity();
}

HeadlineSummary headline_summary(const CampaignColumns& cols, const Headline& h, double level) {
  const CampaignData& d = cols.data();
  HeadlineSummary out;
  out.headline = &h;
  // A metric the file does not hold (written by an older bipedmc): no observation at all, rather
  // than the failures alone ranked as if they were the distribution.
  if (std::find(d.missing_metrics.begin(), d.missing_metrics.end(), h.metric) != d.missing_metrics.end())
    return out;
  const std::vector<double>& column = cols.metric(h.metric);
  std::vector<double> values;
  long worst = -1;
  double worst_v = kNaN;
  for (long i : cols.ok_rows()) {
    const double v = value(column, h, i);
    if (std::isnan(v)) continue;
    values.push_back(v);
    if (worst < 0 || (h.larger_is_worse ? v > worst_v : v < worst_v)) worst = i, worst_v = v;
  }
  out.worst_completed = worst_v;
  if (worst >= 0) out.worst_completed_sample = {worst, cols.sample(worst)};
  out.censored = cols.failed_rows().size();
  for (size_t k = 0; k < out.censored; ++k)
    values.push_back(censored_value(h));
  out.n = values.size();
  if (values.empty()) return out;
  if (out.censored > 0) {
    const long first = cols.failed_rows().front();
    out.worst = censored_value(h);
    out.worst_sample = {first, cols.sample(first)};
    out.worst_status = static_cast<SimStatus>(cols.status()[static_cast<size_t>(first)]);
  } else {
    out.worst = worst_v;
    out.worst_sample = out.worst_completed_sample;
    out.worst_column = headline_column(h, &column[static_cast<size_t>(worst * kMetrics[h.metric].cols)]);
  }
  const std::vector<double> sorted = stats::sorted_finite_or_inf(values);
  for (double p : {0.5, 0.9, 0.99}) {
    const double pq = h.larger_is_worse ? p : 1.0 - p;
    const stats::QuantileEstimate e = stats::quantile_with_ci(sorted, pq, level);
    out.quantiles.push_back({pq, e.value, e.lo, e.hi, e.coverage, e.bounded, ""});
    if (!e.bounded) one_sided_bound(sorted, level, out.quantiles.back());
  }
  return out;
}

/// Mid-ranks of v as a column.
Eigen::VectorXd rank_column(const std::vector<double>& v) {
  const std::vector<double> r = stats::ranks(v);
  return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

/// The ranks of every active coordinate over a set of samples: the same for every headline
/// whose values exist on the same samples, so ranked once.
struct CoordinateRanks {
  std::vector<long> rows;
  Eigen::MatrixXd ranks; ///< rows x coordinates
};

/// Spearman's rho and the PRCC of headline h with every active coordinate (statistics.hpp),
/// from the ranks: the same numbers as stats::spearman and stats::prcc on the values.
Sensitivity sensitivity(const CampaignColumns& cols, const Headline& h, const std::vector<int>& coords,
                        CoordinateRanks& cache) {
  Sensitivity out;
  const std::vector<double>& column = cols.metric(h.metric);
  // The ok samples with a value, and the closed-loop failures tied beyond every value (their
  // mid-rank): a coordinate that drives samples into failure ranks as influential.
  std::vector<long> rows;
  for (long i : cols.ok_rows()) {
    if (!std::isnan(value(column, h, i))) rows.push_back(i);
  }
  const size_t ok_count = rows.size();
  rows.insert(rows.end(), cols.failed_rows().begin(), cols.failed_rows().end());
  const auto k = static_cast<Eigen::Index>(coords.size());
  // Every sample failed (all tied): no rank correlation exists.
  if (ok_count == 0 || rows.size() < static_cast<size_t>(k) + 3) return out;
  const auto n = static_cast<Eigen::Index>(rows.size());
  if (cache.rows != rows) {
    cache.rows = rows;
    cache.ranks.resize(n, k);
    // The values gathered into the matrix of the ranks: the sampled coordinates in one pass
    // over blocks of rows (streamed: one read of the sampled values), a factor column by column.
    std::vector<long> position(static_cast<size_t>(cols.data().n), -1);
    for (size_t r = 0; r < rows.size(); ++r)
      position[static_cast<size_t>(rows[r])] = static_cast<long>(r);
    const long total = cols.data().n;
    for (long first = 0; first < total; first += kSampleBlockRows) {
      const long count = std::min(kSampleBlockRows, total - first);
      const std::vector<double> block = cols.samples(first, count);
      for (long i = first; i < first + count; ++i) {
        const long at = position[static_cast<size_t>(i)];
        if (at < 0) continue;
        for (Eigen::Index c = 0; c < k; ++c)
          if (coords[static_cast<size_t>(c)] < kNumSampled)
            cache.ranks(at, c) =
                block[static_cast<size_t>((i - first) * kNumSampled + coords[static_cast<size_t>(c)])];
      }
    }
    for (Eigen::Index c = 0; c < k; ++c) {
      if (coords[static_cast<size_t>(c)] < kNumSampled) continue;
      const std::vector<double> x = cols.coordinate(coords[static_cast<size_t>(c)]);
      for (size_t r = 0; r < rows.size(); ++r)
        cache.ranks(static_cast<Eigen::Index>(r), c) = x[static_cast<size_t>(rows[r])];
    }
    // Then ranked one coordinate at a time, in place.
    std::vector<double> xc(rows.size());
    for (Eigen::Index c = 0; c < k; ++c) {
      for (size_t r = 0; r < rows.size(); ++r)
        xc[r] = cache.ranks(static_cast<Eigen::Index>(r), c);
      cache.ranks.col(c) = rank_column(xc);
    }
  }
  std::vector<double> yv(rows.size());
  for (size_t r = 0; r < rows.size(); ++r)
    yv[r] = r < ok_count ? value(column, h, rows[r]) : censored_value(h);
  // A response that never moves (torque_limit_active without a limit): no coordinate ranks
  // above another, and a ranking of tied values would name arbitrary ones.
  if (std::all_of(yv.begin(), yv.end(), [&](double y) { return y == yv.front(); })) {
    out.constant = true;
    return out;
  }
  const Eigen::VectorXd ry = rank_column(yv);
  Eigen::MatrixXd R(n, k + 1);
  R.leftCols(k) = cache.ranks;
  R.col(k) = ry;
  const Eigen::VectorXd prcc = stats::prcc_of_ranks(std::move(R));
  std::vector<std::pair<double, int>> order;
  for (Eigen::Index c = 0; c < k; ++c) {
    const double rho = stats::spearman_of_ranks(cache.ranks.col(c), ry);
    out.spearman.push_back(rho);
    out.prcc.push_back(prcc[c]);
    order.emplace_back(std::isnan(prcc[c]) ? (std::isnan(rho) ? 0.0 : std::abs(rho)) : std::abs(prcc[c]),
                       coords[static_cast<size_t>(c)]);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [score, coord] : order)
    out.ranking.push_back(coord);
  out.coords = coords;
  out.computed = true;
  return out;
}

/// k of n with its Clopper-Pearson interval; with n = 0 there is nothing to estimate (NaN).
RateEstimate rate(long k, long n, double level) {
  if (n == 0) return {0, 0, kNaN, kNaN, kNaN, level};
  const stats::Proportion p = stats::clopper_pearson(k, n, level);
  return {p.k, p.n, p.estimate, p.lo, p.hi, p.level};
}

/// The Lyapunov summary and the required friction, in one pass over the samples' blocks
/// (every metric of a block at once, memory flat in N); the ok rows in increasing order, as
/// the analysis of a loaded campaign visits them.
struct BlockPass {
  LyapunovSummary lyapunov;
  std::vector<double> mu, bound, excess; ///< of the ok rows with both values (friction)
  long mu_exceed = 0;                    ///< ok rows above mu_limit
};

void visit_block(const CampaignData& b, double mu_limit, BlockPass& p) {
  LyapunovSummary& out = p.lyapunov;
  for (long k : b.ok_rows) {
    const bool nu_below = max_over(b, kNuRealized, k) < 1.0;
    const bool margin_held = min_over(b, kAlphaMargin, k) >= 1.0;
    out.nu_below_one += nu_below;
    out.alpha_margin_at_least_one += margin_held;
    if (margin_held && max_over(b, kSOutsideFraction, k) > 0.0 && out.margin_held_but_left_layer.size() < 50)
      out.margin_held_but_left_layer.push_back(b.first + k);
  }
  for (long k : b.ok_rows)
    out.k_min_realized = std::min(out.k_min_realized, min_over(b, kKMinRealized, k));
  for (long k : b.ok_rows) {
    const double m = b.at(kMuRequired, k), c = b.at(kMuComBound, k);
    p.mu_exceed += m > mu_limit;
    if (std::isnan(m) || std::isnan(c)) continue;
    p.mu.push_back(m);
    p.bound.push_back(c);
    if (std::isfinite(m) && std::isfinite(c) && c > 0.0) p.excess.push_back(m / c - 1.0);
  }
}

LyapunovSummary lyapunov(const CampaignColumns& cols, LyapunovSummary out) {
  // Over the samples with a controller: a closed-loop failure is not a sample where (20)-(21)
  // held, whatever its values up to the failure.
  out.failed = static_cast<long>(cols.failed_rows().size());
  out.n = static_cast<long>(cols.ok_rows().size()) + out.failed;
  if (cols.ok_rows().empty()) out.k_min_realized = kNaN;
  out.k_min_design = cols.data().study.controller.k_min;
  return out;
}

/// Median of v (mean of the two middle values for an even count); NaN when empty.
double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

double worst(const std::vector<double>& v) {
  return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
}

FrictionSummary friction(const CampaignColumns& cols, BlockPass& p) {
  const CampaignData& d = cols.data();
  FrictionSummary out;
  std::vector<double>& mu = p.mu;
  out.mu_required_worst_completed = worst(mu);
  // A closed-loop failure needed more than the ground gives (slip), more than any mu (contact
  // lost), or cannot say (another failure): ranked beyond every value, as in the headline.
  for (long i : cols.failed_rows()) {
    const auto s = static_cast<SimStatus>(cols.status()[static_cast<size_t>(i)]);
    out.slip += s == SimStatus::kSlip;
    out.contact_lost += s == SimStatus::kContactLost;
    mu.push_back(std::numeric_limits<double>::infinity());
  }
  out.failed = cols.failed_rows().size();
  out.ground_mu = d.study.implementation.ground_mu;
  out.distribution = to_string(d.study.controller.distribution);
  out.n = mu.size();
  out.mu_required_median = median(mu);
  out.mu_required_worst = worst(p.mu);
  out.mu_com_bound_median = median(p.bound);
  out.mu_com_bound_worst = worst(p.bound);
  out.excess_median = median(p.excess);
  out.excess_worst = worst(p.excess);
  return out;
}

} // namespace

namespace {

/// Eigen's matrix products on one thread while it lives: the partial rank correlations are a
/// few small least-squares fits, which parallel products only slow down (their threads spin on
/// a shared machine), and one thread makes the report independent of the machine's cores.
class SingleThreadedEigen {
public:
  SingleThreadedEigen() : threads_(Eigen::nbThreads()) { Eigen::setNbThreads(1); }
  ~SingleThreadedEigen() { Eigen::setNbThreads(threads_); }
  SingleThreadedEigen(const SingleThreadedEigen&) = delete;
  SingleThreadedEigen& operator=(const SingleThreadedEigen&) = delete;

private:
  int threads_;
};

} // namespace

RobustnessReport analyze(const CampaignData& d, const ReportOptions& options) {
  require_current_layout(d, "report on it");
  const SingleThreadedEigen one_thread;
  const CampaignColumns cols(d); // every row of a loaded campaign, or read from a header's file
  RobustnessReport r;
  r.file = d.path;
  r.missing_metrics = d.missing_metric_names();
  r.study = d.study;
  for (int i = 0; i < kNumCoords; ++i)
    r.boundary_layer_bound[i] =
        2.0 * d.study.controller.epsilon[i] / (std::exp(1.0) * d.study.controller.Lambda[i]);
  r.study_name = d.study.name;
  r.study_hash = d.id.study_hash;
  r.seed = std::to_string(d.id.seed);
  r.design = d.id.design;
  r.mode = to_string(d.study.uncertainty.mode);
  r.side = to_string(d.study.uncertainty.side);
  r.distribution = distribution_summary(d.study.uncertainty);
  r.samples = d.n;
  r.done = d.counts.done;
  r.complete_trajectories = cols.ok_rows().size();
  r.status = d.counts.counts;
  for (long i = 0; i < d.n && r.first_failures.size() < 20; ++i) {
    const std::int64_t s = cols.status()[static_cast<size_t>(i)];
    if (s > 0) r.first_failures.push_back({i, static_cast<SimStatus>(s), cols.message(i)});
  }
  r.failure_rate = rate(d.counts.failed(), d.counts.done, options.level);
  r.design_failure_rate = rate(d.counts.design_failures(), d.counts.done, options.level);
  r.closed_loop_failure_rate =
      rate(d.counts.closed_loop_failures(), d.counts.with_controller(), options.level);
  r.requirements = evaluate_requirements(d);
  r.requirements.pass.clear(); // the per-sample table is the campaign file's (/requirements)
  r.requirements.all.clear();
  // One pass over the blocks: the Lyapunov summary, the friction's values, the exceedances.
  BlockPass pass;
  pass.lyapunov.k_min_realized = std::numeric_limits<double>::infinity();
  for_each_sample_block(d, [&](const CampaignData& block) { visit_block(block, d.mu_limit(), pass); });
  // Exceedances: the ok samples above the limit and every closed-loop failure (censored).
  const long mu_exceed = static_cast<long>(cols.failed_rows().size()) + pass.mu_exceed;
  r.mu_limit = d.mu_limit();
  r.mu_exceedance_rate =
      rate(mu_exceed, static_cast<long>(cols.ok_rows().size() + cols.failed_rows().size()), options.level);
  r.worst_case_n = static_cast<long>(cols.ok_rows().size());
  r.delta = options.delta;
  r.epsilon = r.worst_case_n > 0 ? stats::worst_case_epsilon(r.worst_case_n, options.delta) : kNaN;
  r.valid_for_design = d.id.design == "random" ? "yes (independent samples)"
                                               : "approximate: the bound assumes independent random samples";
  std::vector<int> coords =
      Sampler(d.study.campaign.design, d.study.uncertainty, d.n, d.id.seed).active_coordinates();
  for (int f : d.factor_ids) // the varied implementation factors rank beside the box's coordinates
    coords.push_back(kNumSampled + f);
  CoordinateRanks ranks;
  for (size_t k = 0; k < kHeadlines.size(); ++k) {
    r.metrics[k] = headline_summary(cols, kHeadlines[k], options.level);
    r.sensitivity[k] = sensitivity(cols, kHeadlines[k], coords, ranks);
  }
  r.lyapunov = lyapunov(cols, pass.lyapunov);
  r.friction = friction(cols, pass);
  if (!options.search) {
    r.search_section = SearchSection::kOmitted;
  } else if (d.worst_case) {
    r.search_section = SearchSection::kStored;
    r.search = *d.worst_case;
  } else {
    r.search_section = SearchSection::kNotStored;
  }
  return r;
}

} // namespace bipedmc
