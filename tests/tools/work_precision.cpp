// Work-precision study of the integrators on the paper's case (and, with --campaign-check,
// on campaign samples).  Not a test: a measurement tool, built as bipedmc_work_precision.
//
//   bipedmc_work_precision [STUDY] [--out FILE] [--min-time S] [--max-reps N] [--min-reps N]
//                          [--only STEPPER]
//   bipedmc_work_precision [STUDY] --campaign-check N --stepper S --tol T [--threads K]
//
// Reference: fehlberg78 at abs = rel = 1e-13, cross-checked against dopri5 at 1e-12.
// Errors: relative error of max |e| per coordinate (max over the 3 coordinates) and absolute
// error of mu_required, both against the reference.  Time: median wall time of the sample
// (controller design + integration + metrics) over repetitions totalling >= --min-time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <omp.h>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "control/lyapunov_design.hpp"
#include "io/study_file.hpp"
#include "sim/radau5.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

#ifndef BIPEDMC_SOURCE_DIR
#define BIPEDMC_SOURCE_DIR "."
#endif

namespace {

using namespace bipedmc;
using Clock = std::chrono::steady_clock;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRefTol = 1e-13;
const char* const kRefStepper = "fehlberg78";

struct Options {
  std::string study = BIPEDMC_SOURCE_DIR "/studies/paper.toml";
  std::string out;
  double min_time = 0.2; ///< seconds of repetitions per point
  int max_reps = 50;
  int min_reps = 3;
  std::string only; ///< restrict the sweep to one stepper
  long campaign_check = 0;
  std::string stepper;
  double tol = 0.0;
  int threads = 0;
};

[[noreturn]] void usage(const std::string& problem) {
  std::cerr << "bipedmc_work_precision: " << problem << "\n"
            << "usage: bipedmc_work_precision [STUDY] [--out FILE] [--min-time S] [--max-reps N] "
               "[--min-reps N] [--only STEPPER]\n"
            << "       bipedmc_work_precision [STUDY] --campaign-check N --stepper S --tol T "
               "[--threads K]\n"
            << "  (for rk4, --tol is the fixed step dt_fixed [s])\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  bool have_study = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage("missing value of " + a);
      return argv[++i];
    };
    auto number = [&]() {
      const std::string v = value();
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !std::isfinite(x)) usage("bad number '" + v + "' for " + a);
      return x;
    };
    if (a == "--out") {
      o.out = value();
    } else if (a == "--min-time") {
      o.min_time = number();
    } else if (a == "--max-reps") {
      o.max_reps = std::max(1, static_cast<int>(number()));
    } else if (a == "--min-reps") {
      o.min_reps = std::max(1, static_cast<int>(number()));
    } else if (a == "--only") {
      o.only = value();
    } else if (a == "--campaign-check") {
      o.campaign_check = static_cast<long>(number());
      if (o.campaign_check < 1) usage("--campaign-check needs N >= 1");
    } else if (a == "--stepper") {
      o.stepper = value();
    } else if (a == "--tol") {
      o.tol = number();
      if (!(o.tol > 0.0)) usage("--tol must be > 0");
    } else if (a == "--threads") {
      o.threads = static_cast<int>(number());
    } else if (a == "-h" || a == "--help") {
      usage("help");
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option " + a);
    } else if (!have_study) {
      o.study = a;
      have_study = true;
    } else {
      usage("more than one study file");
    }
  }
  if (o.campaign_check > 0 && (o.stepper.empty() || o.tol <= 0.0))
    usage("--campaign-check needs --stepper and --tol");
  return o;
}

/// The study with the integrator replaced: tolerance for the adaptive steppers, dt for rk4.
StudyConfig with_integrator(const StudyConfig& study, const std::string& stepper, double tol_or_dt) {
  StudyConfig s = study;
  s.integrator.stepper = stepper;
  s.integrator.rhs = "reference"; // the diagram of the reference model (results/work_precision.md)
  // radau5 as the diagram was made: RADAU5's own Newton tolerance for the point's tolerance.
  s.integrator.newton_tolerance = ode::radau5::own_newton_tolerance(tol_or_dt);
  if (stepper == "rk4") {
    s.integrator.dt_fixed = tol_or_dt;
  } else {
    s.integrator.abs_tol = tol_or_dt;
    s.integrator.rel_tol = tol_or_dt;
  }
  return s;
}

/// One paper-case sample as a campaign evaluates it: design, integration, metrics.
SampleMetrics run_paper_case(const StudyConfig& s, std::string& message) {
  SimulationResult r;
  try {
    const SimulationSetup setup = make_setup(s, s.perturbation.mode, s.perturbation.errors);
    r = simulate(setup, s.initial, s.integrator);
  } catch (const DesignError& e) {
    r.status =
        e.kind() == DesignError::Kind::kUnreachable ? SimStatus::kUnreachable : SimStatus::kDesignInfeasible;
    r.message = std::string("controller design: ") + e.what();
  }
  SampleMetrics m;
  compute_metrics(r, m);
  message = r.message;
  return m;
}

bool complete(SimStatus s) {
  return s == SimStatus::kOk || s == SimStatus::kContactLost;
}

struct Errors {
  double max_abs_e_rel = kNaN; ///< max over the coordinates of |max|e_i| - ref| / |ref|
  double mu_abs = kNaN;        ///< |mu_required - ref|
};

Errors errors_against(const SampleMetrics& m, const SampleMetrics& ref) {
  Errors e;
  if (!complete(m.status) || !complete(ref.status)) return e;
  e.max_abs_e_rel = 0.0;
  for (int i = 0; i < kNumCoords; ++i) {
    const double r = ref.at(kMaxAbsE, i);
    const double d = std::abs(m.at(kMaxAbsE, i) - r);
    e.max_abs_e_rel = std::max(e.max_abs_e_rel, r != 0.0 ? d / std::abs(r) : d);
    if (std::isnan(d)) e.max_abs_e_rel = kNaN;
  }
  const double mu = m.at(kMuRequired), mu_ref = ref.at(kMuRequired);
  e.mu_abs = (std::isinf(mu) && std::isinf(mu_ref)) ? 0.0 : std::abs(mu - mu_ref);
  return e;
}

std::string status_text(const SampleMetrics& m, const std::string& message) {
  std::string s = to_string(m.status);
  if (!message.empty() && !complete(m.status)) s += ": " + message;
  return s;
}

/// CSV field: quoted when it contains a comma or a quote.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    if (c != '\n') q += c;
  }
  return q + "\"";
}

std::string num(double x, int digits = 6) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream o;
  o.precision(digits);
  o << x;
  return o.str();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

SampleMetrics reference_run(const StudyConfig& study, std::string& message) {
  return run_paper_case(with_integrator(study, kRefStepper, kRefTol), message);
}

void print_metrics(std::ostream& os, const char* label, const SampleMetrics& m) {
  os.precision(15);
  os << label << ": status " << to_string(m.status) << ", max|e| = (" << m.at(kMaxAbsE, 0) << ", "
     << m.at(kMaxAbsE, 1) << ", " << m.at(kMaxAbsE, 2) << "), mu = " << m.at(kMuRequired)
     << ", steps = " << m.at(kSteps) << ", rhs = " << m.at(kRhsEvaluations) << "\n";
}

int sweep(const Options& o, const StudyConfig& study) {
  std::string message;
  const auto t0 = Clock::now();
  const SampleMetrics ref = reference_run(study, message);
  const double ref_time = std::chrono::duration<double>(Clock::now() - t0).count();
  print_metrics(std::cerr, "reference fehlberg78 1e-13", ref);
  std::cerr << "  reference wall time " << ref_time << " s\n";
  if (!complete(ref.status)) {
    std::cerr << "reference run failed: " << message << "\n";
    return 1;
  }
  const SampleMetrics check = run_paper_case(with_integrator(study, "dopri5", 1e-12), message);
  print_metrics(std::cerr, "check     dopri5     1e-12", check);
  const Errors ce = errors_against(check, ref);
  std::cerr.precision(3);
  std::cerr << "  reference agreement: max|e| rel " << ce.max_abs_e_rel << ", mu abs " << ce.mu_abs
            << (ce.max_abs_e_rel <= 1e-9 && ce.mu_abs <= 1e-9 ? " (ok)" : " (WARNING: > 1e-9)") << "\n";

  { // the integrator-independent part of every sample: the controller design (20)-(21)
    std::vector<double> times;
    for (int i = 0; i < 20; ++i) {
      const auto start = Clock::now();
      const SimulationSetup setup = make_setup(study, study.perturbation.mode, study.perturbation.errors);
      times.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      static_cast<void>(setup);
    }
    std::cerr << "  controller design (make_setup, included in time_us): median "
              << num(1e6 * median(times), 4) << " us\n";
  }

  std::ofstream file;
  if (!o.out.empty()) {
    file.open(o.out);
    if (!file) {
      std::cerr << "cannot write " << o.out << "\n";
      return 3;
    }
  }
  std::ostream& os = o.out.empty() ? std::cout : file;
  os << "stepper,tol_or_dt,time_us,rhs,steps,err_max_abs_e_rel,err_mu_abs,status\n";
  // Reference agreement as the first, commented line would break plain CSV readers: the
  // reference and its check go to stderr (and results/work_precision.md) instead.

  const std::vector<double> tols = {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
  const std::vector<double> rosen_tols = {1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
  const std::vector<double> dts = {1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5};
  struct Series {
    const char* stepper;
    const std::vector<double>* values;
  };
  const std::vector<Series> series = {{"dopri5", &tols},
                                      {"cash_karp", &tols},
                                      {"fehlberg78", &tols},
                                      {"rosenbrock4", &rosen_tols},
                                      {"rk4", &dts}};
  for (const Series& s : series) {
    if (!o.only.empty() && o.only != s.stepper) continue;
    for (double v : *s.values) {
      const StudyConfig cfg = with_integrator(study, s.stepper, v);
      std::vector<double> times;
      SampleMetrics m;
      double total = 0.0;
      while (static_cast<int>(times.size()) < o.max_reps &&
             (static_cast<int>(times.size()) < o.min_reps || total < o.min_time)) {
        const auto start = Clock::now();
        m = run_paper_case(cfg, message);
        const double dt = std::chrono::duration<double>(Clock::now() - start).count();
        times.push_back(dt);
        total += dt;
      }
      const Errors e = errors_against(m, ref);
      const double t_us = 1e6 * median(times);
      os << s.stepper << ',' << num(v, 3) << ',' << num(t_us, 5) << ',' << num(m.at(kRhsEvaluations), 10)
         << ',' << num(m.at(kSteps), 10) << ',' << num(e.max_abs_e_rel, 4) << ',' << num(e.mu_abs, 4) << ','
         << csv_field(status_text(m, message)) << '\n';
      os.flush();
      std::cerr << s.stepper << " " << num(v, 3) << ": " << num(t_us, 5) << " us (" << times.size()
                << " reps), err e " << num(e.max_abs_e_rel, 3) << ", err mu " << num(e.mu_abs, 3) << ", "
                << to_string(m.status) << "\n";
    }
  }
  return 0;
}

int campaign_check(const Options& o, const StudyConfig& study) {
  const long n = o.campaign_check;
  // The first n samples of the study's own campaign (same design, seed and N as `bipedmc
  // campaign`), so that they are samples the campaign really evaluates.
  const long n_campaign = std::max(n, study.campaign.samples);
  const Sampler sampler(study.campaign.design, study.uncertainty, n_campaign, study.campaign.seed);
  const StudyConfig cand = with_integrator(study, o.stepper, o.tol);
  const StudyConfig refc = with_integrator(study, kRefStepper, kRefTol);

  std::vector<Errors> err(static_cast<size_t>(n));
  std::vector<SimStatus> st_c(static_cast<size_t>(n)), st_r(static_cast<size_t>(n));
  std::vector<double> t_c(static_cast<size_t>(n)), t_r(static_cast<size_t>(n));
  if (o.threads > 0) omp_set_num_threads(o.threads);
#pragma omp parallel for schedule(dynamic, 1)
  for (long i = 0; i < n; ++i) {
    const auto v = sampler.sample(i);
    std::string msg;
    auto a = Clock::now();
    const SampleMetrics mr = evaluate_sample(refc, v, msg);
    auto b = Clock::now();
    const SampleMetrics mc = evaluate_sample(cand, v, msg);
    auto c = Clock::now();
    const auto k = static_cast<size_t>(i);
    err[k] = errors_against(mc, mr);
    st_c[k] = mc.status;
    st_r[k] = mr.status;
    t_r[k] = std::chrono::duration<double>(b - a).count();
    t_c[k] = std::chrono::duration<double>(c - b).count();
  }

  double max_e = 0.0, max_mu = 0.0;
  long worst_e = -1, worst_mu = -1, compared = 0, status_mismatch = 0, mu_exact = 0;
  std::vector<double> all_e, all_mu;
  for (long i = 0; i < n; ++i) {
    const auto k = static_cast<size_t>(i);
    if (st_c[k] != st_r[k]) ++status_mismatch;
    if (std::isnan(err[k].max_abs_e_rel) && std::isnan(err[k].mu_abs)) continue;
    ++compared;
    all_e.push_back(err[k].max_abs_e_rel);
    all_mu.push_back(err[k].mu_abs);
    if (err[k].mu_abs == 0.0) ++mu_exact;
    if (!(err[k].max_abs_e_rel <= max_e)) {
      max_e = err[k].max_abs_e_rel;
      worst_e = i;
    }
    if (!(err[k].mu_abs <= max_mu)) {
      max_mu = err[k].mu_abs;
      worst_mu = i;
    }
  }
  long status_count[kNumSimStatus] = {};
  for (SimStatus s : st_r)
    ++status_count[static_cast<int>(s)];

  std::cout << "campaign check: " << o.stepper << (o.stepper == "rk4" ? " dt_fixed " : " tol ")
            << num(o.tol, 3) << " against " << kRefStepper << " " << num(kRefTol, 3) << " on samples 0.."
            << n - 1 << " of " << n_campaign << " (" << to_string(study.campaign.design) << ", seed "
            << study.campaign.seed << ")\n";
  std::cout << "  reference statuses:";
  for (int s = 0; s < kNumSimStatus; ++s)
    if (status_count[s] > 0)
      std::cout << " " << to_string(static_cast<SimStatus>(s)) << " " << status_count[s];
  std::cout << "\n  samples compared (both complete): " << compared
            << ", status differs from the reference: " << status_mismatch << "\n";
  std::cout << "  max error of max|e| (relative, max over coordinates): " << num(max_e, 3) << " (sample "
            << worst_e << "), median " << (all_e.empty() ? "nan" : num(median(all_e), 3)) << "\n";
  std::cout << "  max error of mu_required (absolute): " << num(max_mu, 3) << " (sample " << worst_mu
            << "), median " << (all_mu.empty() ? "nan" : num(median(all_mu), 3)) << "; exactly 0 on "
            << mu_exact << " samples (max of |F_x|/F_y at t = 0, before any step)\n";
  std::cout << "  median wall time per sample: candidate " << num(1e6 * median(t_c), 4) << " us, reference "
            << num(1e6 * median(t_r), 4) << " us (" << (o.threads > 0 ? o.threads : omp_get_max_threads())
            << " threads, shared machine: indicative only)\n";
  return status_mismatch == 0 ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  StudyConfig study;
  try {
    study = load_study(o.study);
  } catch (const StudyError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  if (o.campaign_check > 0) return campaign_check(o, study);
  return sweep(o, study);
}
