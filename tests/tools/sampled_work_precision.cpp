// Work-precision diagram of the sampled-data loop (issue #33, item 2; results/sampled_stepper/):
// the hold intervals' steppers on campaign samples of 1 kHz and 5 kHz studies against the
// reference path at 1e-12, and the CPU time per campaign sample beside that of the ideal
// continuous loop (studies/paper.toml, default integrator) measured in the same run.  Not a
// test: a measurement tool, built as bipedmc_sampled_work_precision.
//
//   bipedmc_sampled_work_precision [--samples N] [--reps R] [--csv FILE] [--only VARIANT]
//
// Variants (of results/implementation_1khz/paper_1khz_tuned.toml): 1khz (the study as it is),
// 5khz (control_rate 5000), 1khz_sensing (20-bit encoders, differenced velocity, torque limit
// 120 N m), 1khz_lag (actuator_lag 1 ms), 1khz_rate_limit (3e4 N m/s), 1khz_delay (half a
// period), 1khz_friction (joint_viscous 0.2 N m s, joint_coulomb 1 N m).  Candidates: the path before issue
// #33 (reference right-hand side, Cash-Karp 5(4)), and the fused hold right-hand side (sim/fused_hold.hpp)
// with cash_karp, dopri5 and fehlberg78, each at abs = rel = 1e-6 .. 1e-12.  Reference: the reference path at
// 1e-12.  Error: the worst over the samples of the headline metrics (tests/metric_accuracy.hpp:
// relative, with absolute floors), and of every metric.  Time: CPU time of the calling thread per sample
// (setup, integration, metrics), the median of R passes over the N samples, one thread.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "uq/sampling.hpp"

#include "../metric_accuracy.hpp"

#ifndef BIPEDMC_SOURCE_DIR
#define BIPEDMC_SOURCE_DIR "."
#endif

namespace {

using namespace bipedmc;

struct Options {
  long samples = 200;
  int reps = 3;
  std::string csv;
  std::string only;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--samples")
      o.samples = std::stol(value());
    else if (a == "--reps")
      o.reps = std::stoi(value());
    else if (a == "--csv")
      o.csv = value();
    else if (a == "--only")
      o.only = value();
    else {
      std::cerr
          << "usage: bipedmc_sampled_work_precision [--samples N] [--reps R] [--csv FILE] [--only VARIANT]\n";
      std::exit(2);
    }
  }
  return o;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// The study's integrator replaced.
StudyConfig with_integrator(StudyConfig s, const std::string& rhs, const std::string& stepper, double tol) {
  s.integrator.rhs = rhs;
  s.integrator.stepper = stepper;
  s.integrator.abs_tol = s.integrator.rel_tol = tol;
  return s;
}

/// The first n samples of the study's own campaign (its design, seed and N), with the sensing
/// stream of each (campaign.seed, i), as `bipedmc campaign` evaluates them.
struct Run {
  std::vector<SampleMetrics> metrics;
  double cpu_per_sample = 0.0; ///< [s]
  double steps = 0.0, rhs = 0.0;
};

Run run(const StudyConfig& s, long n, int reps) {
  const Sampler sampler(s.campaign.design, s.uncertainty, std::max(n, s.campaign.samples), s.campaign.seed);
  std::vector<std::array<double, kNumSampled>> v;
  for (long i = 0; i < n; ++i)
    v.push_back(sampler.sample(i));
  Run r;
  r.metrics.resize(static_cast<size_t>(n));
  std::vector<double> times;
  std::string message;
  for (int rep = 0; rep < reps; ++rep) {
    const double t0 = thread_cpu_seconds();
    for (long i = 0; i < n; ++i)
      r.metrics[static_cast<size_t>(i)] =
          evaluate_sample(s, s.uncertainty, v[static_cast<size_t>(i)], message, nullptr,
                          SensingStream{s.campaign.seed, static_cast<std::uint64_t>(i)});
    times.push_back((thread_cpu_seconds() - t0) / static_cast<double>(n));
  }
  r.cpu_per_sample = median(times);
  for (const SampleMetrics& m : r.metrics) {
    r.steps += m.at(kSteps) / static_cast<double>(n);
    r.rhs += m.at(kRhsEvaluations) / static_cast<double>(n);
  }
  return r;
}

struct Variant {
  const char* name;
  void (*apply)(StudyConfig&);
};
const Variant kVariants[] = {
    {"1khz", [](StudyConfig&) {}},
    {"5khz", [](StudyConfig& s) { s.implementation.control_rate = 5000.0; }},
    {"1khz_sensing",
     [](StudyConfig& s) {
       s.implementation.encoder_counts = Vec5::Constant(1 << 20);
       s.implementation.velocity = SensedVelocity::kDifference;
       s.implementation.torque_limit << 0, 120, 120, 120, 120, 120;
     }},
    {"1khz_lag", [](StudyConfig& s) { s.implementation.actuator_lag = 1e-3; }},
    {"1khz_rate_limit", [](StudyConfig& s) { s.implementation.rate_limit = 3e4; }},
    {"1khz_delay", [](StudyConfig& s) { s.implementation.delay = 0.5; }},
    {"1khz_friction",
     [](StudyConfig& s) {
       s.implementation.joint_viscous = Vec6::Constant(0.2);
       s.implementation.joint_coulomb = Vec6::Constant(1.0);
     }},
};

struct Candidate {
  const char* label;
  const char* rhs;
  const char* stepper;
};
const Candidate kCandidates[] = {
    {"before (reference rhs, cash_karp)", "reference", "cash_karp"},
    {"fused cash_karp", "fused", "cash_karp"},
    {"fused dopri5", "fused", "dopri5"},
    {"fused fehlberg78", "fused", "fehlberg78"},
};
constexpr double kTolerances[] = {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
constexpr double kReferenceTol = 1e-12;

} // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  const StudyConfig base =
      load_study(BIPEDMC_SOURCE_DIR "/results/implementation_1khz/paper_1khz_tuned.toml");
  const StudyConfig paper = load_study(BIPEDMC_SOURCE_DIR "/studies/paper.toml");
  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    csv << "variant,candidate,rhs,stepper,tol,cpu_ms_per_sample,ratio_to_ideal,worst_bar_error,worst_bar_"
           "metric,"
           "worst_error,status_mismatches,steps,rhs_evaluations\n";
  }
  // The ideal continuous loop (studies/paper.toml as committed: radau5 + fused at 1e-10).
  const Run ideal = run(paper, o.samples, o.reps);
  std::printf("ideal continuous loop (studies/paper.toml, its integrator): %.4f ms per sample, %.0f steps, "
              "%.0f rhs\n\n",
              1e3 * ideal.cpu_per_sample, ideal.steps, ideal.rhs);
  std::printf("| variant | candidate | tol | CPU ms/sample | / ideal | worst headline error | metric | worst "
              "error (all) | status ≠ | steps | rhs |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Variant& variant : kVariants) {
    if (!o.only.empty() && o.only != variant.name) continue;
    StudyConfig s = base;
    variant.apply(s);
    const Run ref = run(with_integrator(s, "reference", "cash_karp", kReferenceTol), o.samples, 1);
    for (const Candidate& c : kCandidates) {
      for (double tol : kTolerances) {
        const Run r = run(with_integrator(s, c.rhs, c.stepper, tol), o.samples, o.reps);
        WorstError bar, all;
        long mismatches = 0;
        for (size_t i = 0; i < r.metrics.size(); ++i) {
          if (r.metrics[i].status != ref.metrics[i].status) ++mismatches;
          metric_errors(r.metrics[i], ref.metrics[i], "", bar, all);
        }
        const double ms = 1e3 * r.cpu_per_sample, ratio = r.cpu_per_sample / ideal.cpu_per_sample;
        std::printf("| %s | %s | %.0e | %.4f | %.2f | %.2e | %s | %.2e | %ld | %.0f | %.0f |\n", variant.name,
                    c.label, tol, ms, ratio, bar.value, bar.which.c_str(), all.value, mismatches, r.steps,
                    r.rhs);
        std::fflush(stdout);
        if (csv) {
          csv << variant.name << ",\"" << c.label << "\"," << c.rhs << "," << c.stepper << "," << tol << ","
              << ms << "," << ratio << "," << bar.value << "," << bar.which << "," << all.value << ","
              << mismatches << "," << r.steps << "," << r.rhs << "\n";
        }
      }
    }
  }
  std::printf("\nideal continuous loop, measured again after the sweep: %.4f ms per sample\n",
              1e3 * run(paper, o.samples, o.reps).cpu_per_sample);
  return 0;
}
