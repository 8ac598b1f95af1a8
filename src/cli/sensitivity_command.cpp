// bipedmc sensitivity STUDY [--samples N] [--morris R] [--bootstrap B] [--threads K] [--out FILE.h5]
// [--report FILE.md] [--force] [--quiet]: variance-based sensitivity of every headline metric to
// the active coordinates of the study's uncertainty box.
//
// Sobol' first-order and total indices by Saltelli's design (src/uq/sobol_indices.hpp): N
// (d + 2) simulations, d the number of coordinates with a bound > 0 (20 for the paper's box);
// Morris screening (src/uq/morris_screening.hpp): R (d + 1) simulations; beside them the PRCC
// of the 2N independent points of the Saltelli matrices A and B.  The unit points are mapped
// into the box as the campaign's sampler does (Sampler::map_unit: E u one-sided, E (2u - 1)
// symmetric for the uniform default, each marginal's quantile otherwise; a study with a
// correlation is refused, the indices being defined for independent inputs), every point
// is one campaign sample (evaluate_sample) on the parallel loop, results in slots by index:
// bit-identical for any thread count.  Written: an HDF5 file (points, values, indices) and a
// Markdown report with the Sobol' ranking beside the PRCC ranking and their disagreements.
// Exit status 0, 1 when an evaluation failed (its metric is then not estimated), 2 bad input
// or refusal, 3 output not written.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <Eigen/Dense>

#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"
#include "exec/errors.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/thread_count.hpp"
#include "io/build_attributes.hpp"
#include "io/hdf5_file.hpp"
#include "io/study_file.hpp"
#include "report/headline.hpp"
#include "uq/morris_screening.hpp"
#include "uq/sampling.hpp"
#include "uq/sobol_indices.hpp"
#include "uq/statistics.hpp"

namespace bipedmc::cli {

namespace {

using sensitivity::MorrisDesign;
using sensitivity::MorrisResult;
using sensitivity::SaltelliBase;
using sensitivity::SobolIndices;

struct SensitivityArgs {
  std::string study, out, report;
  long samples = 256;
  int morris = 20;
  int bootstrap = 500;
  int threads = 0;
  bool force = false, quiet = false;
};

/// The box coordinates the analysis varies and how a unit value maps into them.
struct Box {
  explicit Box(const Sampler& s) : sampler(s), active(s.active_coordinates()) {}
  const Sampler& sampler;
  std::vector<int> active; ///< storage indices into kSampledNames
  int d() const { return static_cast<int>(active.size()); }
  /// The campaign's map of a unit point: E (2u - 1) / E u for the uniform default, the
  /// marginals' quantiles otherwise (independent: a correlated study is refused).
  std::array<double, kNumSampled> values(const double* u) const { return sampler.map_unit(u); }
};

/// Headline values of every point (row-major points x kNumHeadlines), NaN without a value.
std::vector<double> evaluate_points(const StudyConfig& study, const Box& box, const std::vector<double>& unit,
                                    int threads, long& failed, bool progress) {
  const long n = static_cast<long>(unit.size()) / box.d();
  Progress bar(n, progress, stderr, "simulations");
  std::vector<double> out(static_cast<size_t>(n) * kNumHeadlines, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> ok(static_cast<size_t>(n), 0);
  parallel_for_samples(n, LoopSchedule{threads, 1}, [&](long i) {
    std::string message;
    const SampleMetrics m =
        evaluate_sample(study, box.values(&unit[static_cast<size_t>(i * box.d())]), message);
    ok[static_cast<size_t>(i)] = m.status == SimStatus::kOk;
    for (size_t h = 0; h < kHeadlines.size(); ++h)
      out[static_cast<size_t>(i) * kNumHeadlines + h] = headline_value(
          kHeadlines[h], &m.values[static_cast<size_t>(kMetrics[kHeadlines[h].metric].offset)]);
    bar.tick(m.status != SimStatus::kOk);
  });
  bar.finish_ticks();
  failed = static_cast<long>(std::count(ok.begin(), ok.end(), 0));
  return out;
}

std::vector<double> column(const std::vector<double>& values, size_t h) {
  std::vector<double> c;
  for (size_t k = h; k < values.size(); k += kNumHeadlines)
    c.push_back(values[k]);
  return c;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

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

struct MetricResult {
  bool estimated = false;
  std::string note;
  SobolIndices sobol;
  std::vector<double> prcc;
  MorrisResult morris;
  bool morris_estimated = false;
};

constexpr int kTop = 5;               ///< rankings compared over their first kTop coordinates
constexpr double kInteraction = 0.05; ///< ST's lower bound - S above this: an interacting coordinate
constexpr double kInfluential = 0.05; ///< ST above this: influential
constexpr double kMonotone = 0.2;     ///< |PRCC| below this for an influential one: non-monotone

std::string report_markdown(const StudyConfig& study, const Box& box, const SensitivityArgs& a,
                            const SaltelliBase& base, const MorrisDesign* morris,
                            const std::vector<MetricResult>& results, long failed, double wall) {
  std::ostringstream md;
  const int d = box.d();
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
     << 100 * results[0].sobol.level << " % percentile-bootstrap intervals (" << a.bootstrap
     << " resamples of the N rows); mu* of Morris in the metric's unit per full range of the coordinate"
     << (box.sampler.uniform_independent() ? ""
                                           : " (of its probability: Morris moves u, mapped by the marginal)")
     << ".  "
     << "Rankings by ST and by |PRCC|; they disagree where a coordinate is non-monotone (ST >= "
     << kInfluential << ", |PRCC| < " << kMonotone << ") or interacts (ST - S > " << kInteraction
     << " with ST's lower bound), the two ways a rank-regression measure misses variance.\n\n";
  for (size_t h = 0; h < kHeadlines.size(); ++h) {
    const MetricResult& r = results[h];
    md << "## " << kHeadlines[h].name << " [" << kHeadlines[h].units << "]\n\n";
    if (!r.estimated) {
      md << "Not estimated: " << r.note << ".\n\n";
      continue;
    }
    const SobolIndices& s = r.sobol;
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
      md << "| " << k + 1 << " | " << kSampledNames[static_cast<size_t>(box.active[i])] << " | "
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
      const std::string name = kSampledNames[static_cast<size_t>(box.active[i])];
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
        notes.push_back(std::string(kSampledNames[static_cast<size_t>(box.active[i])]) + " is #" +
                        std::to_string(k + 1) + " by |PRCC| but #" + std::to_string(st_rank) +
                        " by ST (ST = " + fixed(s.total[i]) + ")");
    }
    for (int i = 0; i < d; ++i)
      if (s.total_lo[static_cast<size_t>(i)] - s.first[static_cast<size_t>(i)] > kInteraction)
        notes.push_back(std::string(kSampledNames[static_cast<size_t>(box.active[static_cast<size_t>(i)])]) +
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

void write_h5(const std::string& path, const StudyConfig& study, const Box& box, const SaltelliBase& base,
              const std::vector<double>& unit, const std::vector<double>& values, const MorrisDesign* morris,
              const std::vector<double>& morris_values, const std::vector<MetricResult>& results) {
  H5File file = H5File::create(path, H5File::Create::kTruncate);
  {
    H5Group root = file.root();
    root.write_string_attribute("tool", "bipedmc");
    write_build_attributes(root); // version, isa
    root.write_string_attribute("kind", "sensitivity");
    root.write_string_attribute("study_text", study.source_text);
    root.write_string_attribute("study_path", study.source_path);
    std::vector<std::string> names, headlines;
    for (int c : box.active)
      names.push_back(kSampledNames[static_cast<size_t>(c)]);
    for (const Headline& h : kHeadlines)
      headlines.push_back(h.name);
    root.write_strings_attribute("coordinates", names);
    root.write_strings_attribute("headlines", headlines);
    const int d = box.d();
    H5Group sobol = root.create_group("sobol");
    sobol.write_int_attribute("N", base.n);
    sobol.write_int_attribute("d", d);
    sobol.write_int_attribute("evaluations", base.evaluations());
    sobol.write_string_attribute("design",
                                 "Saltelli: blocks A, B, A_B^(i) (i = 0..d-1) of N rows each; A, B from "
                                 "the 2d-dimensional Sobol' sequence");
    sobol.write_string_attribute("estimators", "S: Saltelli 2010; ST: Jansen 1999; percentile bootstrap");
    sobol.write_dataset("unit_points", unit.data(), static_cast<hsize_t>(base.evaluations()),
                        static_cast<hsize_t>(d));
    sobol.write_dataset("values", values.data(), static_cast<hsize_t>(base.evaluations()), kNumHeadlines);
    for (size_t h = 0; h < kHeadlines.size(); ++h) {
      const MetricResult& r = results[h];
      H5Group g = root.create_group(kHeadlines[h].name);
      g.write_string_attribute("units", kHeadlines[h].units);
      g.write_int_attribute("estimated", r.estimated);
      if (!r.estimated) {
        g.write_string_attribute("note", r.note);
        continue;
      }
      g.write_double_attribute("variance", r.sobol.variance);
      g.write_double_attribute("level", r.sobol.level);
      g.write_dataset("first", r.sobol.first);
      g.write_dataset("first_lo", r.sobol.first_lo);
      g.write_dataset("first_hi", r.sobol.first_hi);
      g.write_dataset("total", r.sobol.total);
      g.write_dataset("total_lo", r.sobol.total_lo);
      g.write_dataset("total_hi", r.sobol.total_hi);
      g.write_dataset("prcc", r.prcc);
      if (r.morris_estimated) {
        g.write_dataset("morris_mu_star", r.morris.mu_star);
        g.write_dataset("morris_mu", r.morris.mu);
        g.write_dataset("morris_sigma", r.morris.sigma);
      }
    }
    if (morris) {
      H5Group m = root.create_group("morris");
      m.write_int_attribute("trajectories", morris->r);
      m.write_int_attribute("levels", morris->levels);
      m.write_dataset("unit_points", morris->points.data(), static_cast<hsize_t>(morris->evaluations()),
                      static_cast<hsize_t>(d));
      m.write_dataset("values", morris_values.data(), static_cast<hsize_t>(morris->evaluations()),
                      kNumHeadlines);
    }
  }
  file.close();
}

int run(const SensitivityArgs& a) {
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  const std::string out =
      a.out.empty() ? std::filesystem::path(a.study).stem().string() + "_sensitivity.h5" : a.out;
  const std::string report =
      a.report.empty() ? (std::filesystem::path(out).replace_extension("").string() + ".md") : a.report;
  try {
    for (const std::string& p : {out, report})
      if (!a.force && std::filesystem::exists(p)) throw OutputExists(p);
    const Sampler sampler(study.campaign.design, study.uncertainty, 1, study.campaign.seed);
    // Saltelli's estimators and the Morris design assume independent inputs: with dependent
    // ones the variance decomposition is not unique (src/uq/README.md, "Distributions").
    if (sampler.correlated())
      throw RefusalError("sensitivity: " + a.study +
                         ": uncertainty.correlation_m_I is nonzero; Sobol' indices and Morris effects are "
                         "defined for independent inputs: set it to 0 for this command");
    const Box box(sampler);
    const int d = box.d();
    if (d < 1)
      throw UsageError("sensitivity: the uncertainty box of " + a.study +
                       " has no coordinate with a bound > 0");
    const int threads = thread_count(a.threads, study.campaign.threads);
    const auto start = std::chrono::steady_clock::now();
    const SaltelliBase base = sensitivity::saltelli_base(a.samples, d);
    std::vector<double> unit(static_cast<size_t>(base.evaluations() * d));
    for (int block = 0; block < d + 2; ++block)
      for (long j = 0; j < base.n; ++j)
        base.point(block, j, &unit[static_cast<size_t>((block * base.n + j) * d)]);
    if (!a.quiet)
      std::cerr << "sensitivity: " << base.evaluations() << " Saltelli simulations (N = " << base.n
                << ", d = " << d << ") on " << threads << " threads\n";
    long failed = 0, morris_failed = 0;
    const std::vector<double> values = evaluate_points(study, box, unit, threads, failed, !a.quiet);
    std::unique_ptr<MorrisDesign> morris;
    std::vector<double> morris_values;
    if (a.morris > 0) {
      morris =
          std::make_unique<MorrisDesign>(sensitivity::morris_design(a.morris, d, 4, study.campaign.seed));
      if (!a.quiet) std::cerr << "sensitivity: " << morris->evaluations() << " Morris simulations\n";
      morris_values = evaluate_points(study, box, morris->points, threads, morris_failed, !a.quiet);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::vector<MetricResult> results(kHeadlines.size());
    for (size_t h = 0; h < kHeadlines.size(); ++h) {
      MetricResult& r = results[h];
      const std::vector<double> f = column(values, h);
      if (!all_finite(f)) {
        r.note =
            std::to_string(std::count_if(f.begin(), f.end(), [](double x) { return !std::isfinite(x); })) +
            " of " + std::to_string(f.size()) + " evaluations without a finite value";
        continue;
      }
      r.estimated = true;
      r.sobol = sensitivity::sobol_indices(f, base.n, d, a.bootstrap, 0.95, study.campaign.seed + h);
      Eigen::MatrixXd X(2 * base.n, d);
      Eigen::VectorXd y(2 * base.n);
      for (long j = 0; j < 2 * base.n; ++j) {
        for (int k = 0; k < d; ++k)
          X(j, k) = unit[static_cast<size_t>(j * d + k)];
        y(j) = f[static_cast<size_t>(j)];
      }
      const Eigen::VectorXd p = stats::prcc(X, y);
      r.prcc.assign(p.data(), p.data() + p.size());
      if (morris) {
        const std::vector<double> fm = column(morris_values, h);
        if (all_finite(fm)) {
          r.morris = sensitivity::morris_effects(*morris, fm);
          r.morris_estimated = true;
        }
      }
    }
    const std::string tmp = out + ".tmp";
    write_h5(tmp, study, box, base, unit, values, morris.get(), morris_values, results);
    std::filesystem::rename(tmp, out);
    const std::string md =
        report_markdown(study, box, a, base, morris.get(), results, failed + morris_failed, wall);
    write_text_file_atomically(report, md, true);
    if (!a.quiet) std::cout << md;
    std::cout << "wrote " << out << " and " << report << " ("
              << base.evaluations() + (morris ? morris->evaluations() : 0) << " simulations, "
              << fixed(wall, 1) << " s)\n";
    return failed + morris_failed > 0 ? kExitRunFailed : kExitOk;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_sensitivity_command(CLI::App& app) {
  auto args = std::make_shared<SensitivityArgs>();
  CLI::App* sub = app.add_subcommand(
      "sensitivity",
      "Sobol' indices (Saltelli design), Morris screening and PRCC of every headline metric over the box");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  add_integer_option(sub, "--samples,-n", args->samples, 2L, 1L << 30,
                     "N of the Saltelli design (N (d + 2) simulations)");
  add_integer_option(sub, "--morris", args->morris, 0, 100000,
                     "Morris trajectories R (R (d + 1) simulations; 0: no screening)");
  add_integer_option(sub, "--bootstrap", args->bootstrap, 10, 100000,
                     "Bootstrap resamples of the index intervals");
  add_integer_option(sub, "--threads,-j", args->threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  sub->add_option("--out,-o", args->out, "HDF5 output (default: <study stem>_sensitivity.h5)");
  sub->add_option("--report", args->report, "Markdown report (default: the output with .md)");
  sub->add_flag("--force", args->force, "Replace existing outputs");
  sub->add_flag("--quiet,-q", args->quiet, "No progress and no report on stdout");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
