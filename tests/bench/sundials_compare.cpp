// The maintained library on the paper-case closed loop: SUNDIALS' CVODE (variable-order BDF,
// dense direct linear solver, its own difference-quotient Jacobian) and ARKODE's ARKStep
// (implicit SDIRK of order 4 and 5), against Odeint's dopri5 (today's default) and the
// project's Radau IIA-5, all on the same ClosedLoop::rhs and output grid (101 rows).
//
//   bipedmc_sundials_compare [STUDY] [--reps N]
//   bipedmc_sundials_compare [STUDY] --campaign N [--rhs fused]
//       (every metric on campaign samples 0..N-1; --rhs: the candidates' integrator.rhs, the
//       dopri5 1e-12 reference always runs the reference right-hand side)
//   bipedmc_sundials_compare --bar N STUDY... [--cand STEPPER:TOL[:RHS[:JACOBIAN_RATE[:NEWTON_TOL]]]]...
//       (issue #13's accuracy bar: for each study, campaign samples 0..N-1 (N = 0: none) and
//       the study's own simulation, every candidate against dopri5 1e-12; the worst relative
//       error over the metrics and over every metric, with the metric and sample)
//
// For every method and tolerance (abs = rel = tol) it prints steps, right-hand sides (the
// Jacobian's difference quotients included), the median wall time of N repetitions relative to
// dopri5 at 1e-7 measured in the same run, and the error against dopri5 at abs = rel = 1e-12:
//   err_e:  max over the three coordinates of |max_k |e_i(t_k)| - ref| / ref   (e = p - p_d),
//   err_x:  max over the grid and the nine states of |x - x_ref| / max_k |x_ref| (per state).
// results/performance.md ("The library first") has the table and the command.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <arkode/arkode_arkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "io/study_file.hpp"
#include "sim/closed_loop.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

#include "../metric_accuracy.hpp"

namespace {

using namespace bipedmc;
using Clock = std::chrono::steady_clock;
using Trajectory = std::vector<State>;

struct Run {
  Trajectory x;
  long steps = 0, rhs = 0;
  bool ok = true;
};

struct LoopProblem {
  SimulationSetup setup;
  SlidingModeController controller;
  ClosedLoop loop;
  State x0{};
  ode::Grid grid;
  mutable LoopWorkspace ws;
  explicit LoopProblem(const StudyConfig& s)
      : setup(make_setup(s, s.perturbation.mode, s.perturbation.errors)),
        controller(setup.estimate, setup.controller), loop(setup.plant, controller, setup.reference) {
    const ReferencePoint r0 = setup.reference.at(0.0);
    for (int i = 0; i < kNumCoords; ++i) {
      x0[kStateP + i] = r0.p[i] + s.initial.p_error[i];
      x0[kStatePdot + i] = r0.p_dot[i] + s.initial.p_dot_error[i];
    }
    grid = {static_cast<int>(output_row_count(setup.reference.duration(), s.integrator)),
            s.integrator.dt_output};
  }
};

Run run_odeint(const LoopProblem& p, ode::Stepper stepper, double tol) {
  Run r;
  r.x.resize(static_cast<size_t>(p.grid.n));
  ode::StepperSettings st;
  st.stepper = stepper;
  st.abs_tol = st.rel_tol = tol;
  ode::Stats stats;
  ode::integrate_on_grid([&](const State& x, State& d, double t) { p.loop.rhs(x, d, t, p.ws); }, p.x0, st,
                         p.grid, [&](const State& x, double, int k) { r.x[static_cast<size_t>(k)] = x; },
                         stats);
  r.steps = stats.steps;
  r.rhs = stats.rhs_evaluations;
  return r;
}

int sundials_rhs(double t, N_Vector y, N_Vector ydot, void* user) {
  const LoopProblem& p = *static_cast<const LoopProblem*>(user);
  State x, d;
  std::copy_n(N_VGetArrayPointer(y), kStateSize, x.begin());
  try {
    p.loop.rhs(x, d, t, p.ws);
  } catch (const SimulationFailure&) {
    return 1; // recoverable: the solver shortens the step
  }
  std::copy_n(d.begin(), kStateSize, N_VGetArrayPointer(ydot));
  return 0;
}

enum class Library { kCvodeBdf, kArkDirk4, kArkDirk5 };

Run run_sundials(const LoopProblem& p, Library lib, double tol) {
  Run r;
  r.x.resize(static_cast<size_t>(p.grid.n));
  SUNContext ctx;
  SUNContext_Create(nullptr, &ctx);
  N_Vector y = N_VNew_Serial(kStateSize, ctx);
  std::copy(p.x0.begin(), p.x0.end(), N_VGetArrayPointer(y));
  SUNMatrix A = SUNDenseMatrix(kStateSize, kStateSize, ctx);
  SUNLinearSolver ls = SUNLinSol_Dense(y, A, ctx);
  void* mem = nullptr;
  if (lib == Library::kCvodeBdf) {
    mem = CVodeCreate(CV_BDF, ctx);
    CVodeInit(mem, sundials_rhs, 0.0, y);
    CVodeSetUserData(mem, const_cast<LoopProblem*>(&p));
    CVodeSStolerances(mem, tol, tol);
    CVodeSetLinearSolver(mem, ls, A);
    CVodeSetMaxNumSteps(mem, 1000000);
  } else {
    mem = ARKStepCreate(nullptr, sundials_rhs, 0.0, y, ctx);
    ARKStepSetUserData(mem, const_cast<LoopProblem*>(&p));
    ARKStepSStolerances(mem, tol, tol);
    ARKStepSetLinearSolver(mem, ls, A);
    ARKStepSetOrder(mem, lib == Library::kArkDirk4 ? 4 : 5);
    ARKStepSetMaxNumSteps(mem, 1000000);
  }
  std::copy_n(N_VGetArrayPointer(y), kStateSize, r.x[0].begin());
  for (int k = 1; k < p.grid.n; ++k) {
    double t = 0.0;
    const int flag = lib == Library::kCvodeBdf ? CVode(mem, p.grid.time(k), y, &t, CV_NORMAL)
                                               : ARKStepEvolve(mem, p.grid.time(k), y, &t, ARK_NORMAL);
    if (flag < 0) {
      r.ok = false;
      break;
    }
    std::copy_n(N_VGetArrayPointer(y), kStateSize, r.x[static_cast<size_t>(k)].begin());
  }
  long nst = 0, nfe = 0, nfi = 0, nfels = 0;
  if (lib == Library::kCvodeBdf) {
    CVodeGetNumSteps(mem, &nst);
    CVodeGetNumRhsEvals(mem, &nfe);
    CVodeGetNumLinRhsEvals(mem, &nfels);
    CVodeFree(&mem);
  } else {
    ARKStepGetNumSteps(mem, &nst);
    ARKStepGetNumRhsEvals(mem, &nfe, &nfi);
    ARKStepGetNumLinRhsEvals(mem, &nfels);
    ARKStepFree(&mem);
  }
  r.steps = nst;
  r.rhs = nfe + nfi + nfels;
  SUNLinSolFree(ls);
  SUNMatDestroy(A);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  return r;
}

/// max_k |p_i(t_k) - p_d,i(t_k)| for i = 0, 1, 2.
std::array<double, 3> max_abs_e(const LoopProblem& p, const Trajectory& x) {
  std::array<double, 3> m{};
  for (int k = 0; k < p.grid.n; ++k) {
    const ReferencePoint r = p.setup.reference.at(p.grid.time(k));
    for (int i = 0; i < 3; ++i)
      m[static_cast<size_t>(i)] = std::max(
          m[static_cast<size_t>(i)], std::abs(x[static_cast<size_t>(k)][static_cast<size_t>(i)] - r.p[i]));
  }
  return m;
}

double err_e(const LoopProblem& p, const Trajectory& x, const Trajectory& ref) {
  const auto a = max_abs_e(p, x), b = max_abs_e(p, ref);
  double e = 0.0;
  for (size_t i = 0; i < 3; ++i)
    e = std::max(e, std::abs(a[i] - b[i]) / b[i]);
  return e;
}

double err_x(const Trajectory& x, const Trajectory& ref) {
  double e = 0.0;
  for (size_t j = 0; j < static_cast<size_t>(kStateSize); ++j) {
    double scale = 0.0, diff = 0.0;
    for (size_t k = 0; k < ref.size(); ++k) {
      scale = std::max(scale, std::abs(ref[k][j]));
      diff = std::max(diff, std::abs(x[k][j] - ref[k][j]));
    }
    if (scale > 0.0) e = std::max(e, diff / scale);
  }
  return e;
}

/// Worst relative error over every metric (steps, rhs, wall time aside), |a - b| / (|b| + floor),
/// and the metric's name; NaN in both counts as equal, NaN in one as an infinite error.
std::pair<double, std::string> worst_metric_error(const SampleMetrics& m, const SampleMetrics& ref,
                                                  double floor) {
  double worst = 0.0;
  std::string which = "-";
  for (int k = 0; k < kNumMetrics; ++k) {
    const Metric metric = static_cast<Metric>(k);
    if (metric == kSteps || metric == kRhsEvaluations || metric == kWallTime) continue;
    for (int c = 0; c < kMetrics[static_cast<size_t>(k)].cols; ++c) {
      const double a = m.at(metric, c), b = ref.at(metric, c);
      if (std::isnan(a) && std::isnan(b)) continue;
      double e = std::abs(a - b) / (std::abs(b) + floor);
      if (std::isnan(e)) e = INFINITY;
      if (!(e <= worst)) {
        worst = e;
        which = std::string(kMetrics[static_cast<size_t>(k)].name) + "[" + std::to_string(c) + "]";
      }
    }
  }
  return {worst, which};
}

/// Samples 0..n-1 of the study's campaign: dopri5 1e-12 against each candidate.
int campaign_check(const StudyConfig& study, long n, const std::vector<std::pair<std::string, double>>& cands,
                   const std::string& rhs) {
  const Sampler sampler(study.campaign.design, study.uncertainty, std::max(n, study.campaign.samples),
                        study.campaign.seed);
  const auto with = [&](const std::string& stepper, double tol) {
    StudyConfig s = study;
    s.integrator.stepper = stepper;
    s.integrator.rhs = "reference"; // the studies' default is the fused one since issue #13
    s.integrator.abs_tol = s.integrator.rel_tol = tol;
    s.integrator.newton_tolerance = ode::radau5::own_newton_tolerance(tol); // as these tables were made
    return s;
  };
  const StudyConfig refc = with("dopri5", 1e-12); // reference right-hand side
  std::vector<SampleMetrics> ref(static_cast<size_t>(n));
#pragma omp parallel for schedule(dynamic, 1)
  for (long i = 0; i < n; ++i) {
    std::string msg;
    ref[static_cast<size_t>(i)] = evaluate_sample(refc, sampler.sample(i), msg);
  }
  std::printf(
      "\ncampaign samples 0..%ld of %s (dopri5 1e-12 reference; metric error |a - b| / (|b| + 1e-8))\n\n",
      n - 1, study.source_path.c_str());
  std::printf("candidates with integrator.rhs = %s\n\n", rhs.c_str());
  std::printf("| stepper | tol | status differs | worst metric error | metric (sample) | median | steps "
              "(mean) | rhs (mean) |\n");
  std::printf("|---|---:|---:|---:|---|---:|---:|---:|\n");
  for (const auto& [stepper, tol] : cands) {
    StudyConfig c = with(stepper, tol);
    c.integrator.rhs = rhs;
    std::vector<SampleMetrics> m(static_cast<size_t>(n));
#pragma omp parallel for schedule(dynamic, 1)
    for (long i = 0; i < n; ++i) {
      std::string msg;
      m[static_cast<size_t>(i)] = evaluate_sample(c, sampler.sample(i), msg);
    }
    long differ = 0;
    double worst = 0.0, steps = 0.0, rhs = 0.0;
    std::string which;
    std::vector<double> all;
    for (long i = 0; i < n; ++i) {
      const auto k = static_cast<size_t>(i);
      if (m[k].status != ref[k].status) ++differ;
      const auto [e, w] = worst_metric_error(m[k], ref[k], 1e-8);
      all.push_back(e);
      if (!(e <= worst)) {
        worst = e;
        which = w + " (" + std::to_string(i) + ")";
      }
      steps += m[k].at(kSteps) / static_cast<double>(n);
      rhs += m[k].at(kRhsEvaluations) / static_cast<double>(n);
    }
    std::sort(all.begin(), all.end());
    std::printf("| %s | %.0e | %ld | %.1e | %s | %.1e | %.1f | %.1f |\n", stepper.c_str(), tol, differ, worst,
                which.c_str(), all[all.size() / 2], steps, rhs);
  }
  return 0;
}

struct Candidate {
  std::string stepper;
  double tol = 1e-7;
  std::string rhs = "reference";
  double jacobian_rate = 1e-3;
  double newton_tolerance = -1.0; ///< radau5's κ; < 0: RADAU5's own, min(0.03, rtol'^½)
  std::string label() const {
    char buf[160];
    if (newton_tolerance < 0.0)
      std::snprintf(buf, sizeof buf, "%s %.0e %s, J rate %g", stepper.c_str(), tol, rhs.c_str(),
                    jacobian_rate);
    else
      std::snprintf(buf, sizeof buf, "%s %.0e %s, J rate %g, Newton %g", stepper.c_str(), tol, rhs.c_str(),
                    jacobian_rate, newton_tolerance);
    return buf;
  }
};

Candidate parse_candidate(const std::string& text) {
  Candidate c;
  std::vector<std::string> part;
  size_t a = 0;
  for (;;) {
    const size_t b = text.find(':', a);
    part.push_back(text.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  c.stepper = part.at(0);
  if (part.size() > 1) c.tol = std::stod(part[1]);
  if (part.size() > 2) c.rhs = part[2];
  if (part.size() > 3) c.jacobian_rate = std::stod(part[3]);
  if (part.size() > 4) c.newton_tolerance = std::stod(part[4]);
  return c;
}

StudyConfig with_candidate(const StudyConfig& study, const Candidate& c) {
  StudyConfig s = study;
  s.integrator.stepper = c.stepper;
  s.integrator.abs_tol = s.integrator.rel_tol = c.tol;
  s.integrator.rhs = c.rhs;
  s.integrator.jacobian_rate = c.jacobian_rate;
  // RADAU5's own stopping tolerance of the Newton iteration unless the candidate names one.
  s.integrator.newton_tolerance =
      c.newton_tolerance < 0.0 ? ode::radau5::own_newton_tolerance(c.tol) : c.newton_tolerance;
  return s;
}

/// Issue #13's bar on each study: campaign samples 0..n-1 and the study's own simulation.
int bar_check(const std::vector<std::string>& paths, long n, const std::vector<Candidate>& cands) {
  std::printf(
      "issue #13 accuracy bar: error |a - b| / max(|b|, floor of the metric) against dopri5 1e-12 (reference "
      "rhs; floors in metric_floor, alpha_margin by its reciprocal);\n"
      "'bar' = max|e|, mu_required, mu_com_bound, min_normal_force, peak_tau, nu_realized, alpha_margin,\n"
      "k_min_realized; 'all' = every metric of compute_metrics (steps, rhs, wall time aside)\n\n");
  std::printf(
      "| study | candidate | status differs | worst, bar metrics | where | worst, all metrics | where | "
      "steps (mean) | rhs (mean) |\n");
  std::printf("|---|---|---:|---:|---|---:|---|---:|---:|\n");
  for (const std::string& path : paths) {
    const StudyConfig study = load_study(path);
    const Sampler sampler(study.campaign.design, study.uncertainty, std::max(n, study.campaign.samples),
                          study.campaign.seed);
    const Candidate refc{"dopri5", 1e-12, "reference", 1e-3};
    const auto run_all = [&](const Candidate& c) {
      const StudyConfig s = with_candidate(study, c);
      std::vector<SampleMetrics> m(static_cast<size_t>(n + 1));
      compute_metrics(simulate(s), m[static_cast<size_t>(n)]); // the study's own case, last
#pragma omp parallel for schedule(dynamic, 1)
      for (long i = 0; i < n; ++i) {
        std::string msg;
        m[static_cast<size_t>(i)] = evaluate_sample(s, sampler.sample(i), msg);
      }
      return m;
    };
    const std::vector<SampleMetrics> ref = run_all(refc);
    std::string name = path.substr(path.find_last_of('/') + 1);
    for (const Candidate& c : cands) {
      const std::vector<SampleMetrics> m = run_all(c);
      long differ = 0;
      double steps = 0.0, rhs = 0.0;
      WorstError bar, all;
      for (long i = 0; i <= n; ++i) {
        const auto k = static_cast<size_t>(i);
        if (m[k].status != ref[k].status) ++differ;
        metric_errors(m[k], ref[k], i == n ? " (own case)" : " (" + std::to_string(i) + ")", bar, all);
        steps += m[k].at(kSteps) / static_cast<double>(n + 1);
        rhs += m[k].at(kRhsEvaluations) / static_cast<double>(n + 1);
      }
      if (std::getenv("BAR_VERBOSE")) {
        const SampleMetrics &a = m[static_cast<size_t>(n)], &b = ref[static_cast<size_t>(n)];
        for (Metric k : {kMaxAbsE, kNuRealized, kAlphaMargin, kAlphaRequired, kMaxAbsEDot})
          for (int col = 0; col < kMetrics[k].cols; ++col)
            std::printf("  own case %s[%d]: %.6e ref %.6e\n", kMetrics[k].name, col, a.at(k, col),
                        b.at(k, col));
      }
      std::printf("| %s (%ld + 1) | %s | %ld | %.1e | %s | %.1e | %s | %.1f | %.1f |\n", name.c_str(), n,
                  c.label().c_str(), differ, bar.value, bar.which.c_str(), all.value, all.which.c_str(),
                  steps, rhs);
      std::fflush(stdout);
    }
  }
  return 0;
}

double median_time(int reps, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto a = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

} // namespace

int main(int argc, char** argv) {
  std::string path = std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml";
  int reps = 21;
  long campaign = 0;
  std::string rhs = "reference";
  long bar = -1;
  std::vector<std::string> bar_paths;
  std::vector<Candidate> bar_cands;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--bar" && i + 1 < argc) {
      bar = std::max(0L, std::stol(argv[++i]));
    } else if (a == "--cand" && i + 1 < argc) {
      bar_cands.push_back(parse_candidate(argv[++i]));
    } else if (bar >= 0 && a.rfind("--", 0) != 0) {
      bar_paths.push_back(a);
    } else if (a == "--reps" && i + 1 < argc) {
      reps = std::max(1, std::stoi(argv[++i]));
    } else if (a == "--rhs" && i + 1 < argc) {
      rhs = argv[++i];
    } else if (a == "--campaign" && i + 1 < argc) {
      campaign = std::max(1L, std::stol(argv[++i]));
    } else {
      path = a;
    }
  }
  if (bar >= 0) {
    if (bar_cands.empty()) {
      for (const char* r : {"reference", "fused"})
        bar_cands.push_back({"dopri5", 1e-7, r, 1e-3});
      for (double tol : {1e-8, 1e-9, 1e-10, 1e-11})
        for (double jr : {1e-3, 1e-2})
          bar_cands.push_back({"radau5", tol, "fused", jr});
    }
    return bar_check(bar_paths, bar, bar_cands);
  }
  const StudyConfig study = load_study(path);
  if (campaign > 0) {
    return campaign_check(study, campaign,
                          {{"dopri5", 1e-7}, {"radau5", 1e-9}, {"radau5", 1e-10}, {"radau5", 1e-11}}, rhs);
  }
  const LoopProblem p(study);
  const Run ref = run_odeint(p, ode::Stepper::kDopri5, 1e-12);
  const double t_base = median_time(reps, [&] { run_odeint(p, ode::Stepper::kDopri5, 1e-7); });

  std::printf("%s, %d output rows; reference dopri5 1e-12: %ld steps, %ld rhs\n", path.c_str(), p.grid.n,
              ref.steps, ref.rhs);
  std::printf("time is the median of %d runs relative to dopri5 1e-7 in the same run\n\n", reps);
  std::printf("| method | tol | steps | rhs | time / dopri5 1e-7 | err max\\|e\\| (rel) | err x (rel) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  struct Method {
    const char* name;
    std::function<Run(double)> run;
  };
  const std::vector<Method> methods = {
      {"odeint dopri5", [&](double tol) { return run_odeint(p, ode::Stepper::kDopri5, tol); }},
      {"cvode BDF (1-5)", [&](double tol) { return run_sundials(p, Library::kCvodeBdf, tol); }},
      {"arkode SDIRK 4", [&](double tol) { return run_sundials(p, Library::kArkDirk4, tol); }},
      {"arkode SDIRK 5", [&](double tol) { return run_sundials(p, Library::kArkDirk5, tol); }},
      {"bipedmc radau5", [&](double tol) { return run_odeint(p, ode::Stepper::kRadau5, tol); }},
  };
  for (const Method& m : methods) {
    for (double tol : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10}) {
      const Run r = m.run(tol);
      const double t = median_time(reps, [&] { m.run(tol); });
      std::printf("| %s | %.0e | %ld | %ld | %.2f | %.1e | %.1e |%s\n", m.name, tol, r.steps, r.rhs,
                  t / t_base, r.ok ? err_e(p, r.x, ref.x) : NAN, r.ok ? err_x(r.x, ref.x) : NAN,
                  r.ok ? "" : " failed");
    }
  }
  // Every metric of compute_metrics (steps, rhs and wall time aside) through simulate(), for
  // the steppers of the product: the worst relative error |a - b| / (|b| + 1e-12 / 1e-4).
  std::printf("\n| stepper | tol | steps | worst metric error (rel) | metric |\n|---|---:|---:|---:|---|\n");
  const auto metrics_of = [&](const char* stepper, double tol) {
    StudyConfig s = study;
    s.integrator.stepper = stepper;
    s.integrator.rhs = "reference"; // the studies' default is the fused one since issue #13
    s.integrator.abs_tol = s.integrator.rel_tol = tol;
    s.integrator.newton_tolerance = ode::radau5::own_newton_tolerance(tol); // as these tables were made
    SampleMetrics m;
    compute_metrics(simulate(s), m);
    return m;
  };
  const SampleMetrics mref = metrics_of("dopri5", 1e-12);
  const std::vector<std::pair<const char*, double>> cands = {{"dopri5", 1e-7},  {"radau5", 1e-7},
                                                             {"radau5", 1e-8},  {"radau5", 1e-9},
                                                             {"radau5", 1e-10}, {"radau5", 1e-11}};
  for (const auto& [stepper, tol] : cands) {
    const SampleMetrics m = metrics_of(stepper, tol);
    double worst = 0.0;
    std::string which;
    for (int k = 0; k < kNumMetrics; ++k) {
      const Metric metric = static_cast<Metric>(k);
      if (metric == kSteps || metric == kRhsEvaluations || metric == kWallTime) continue;
      for (int c = 0; c < kMetrics[static_cast<size_t>(k)].cols; ++c) {
        const double a = m.at(metric, c), b = mref.at(metric, c);
        if (std::isnan(a) && std::isnan(b)) continue;
        const double e = std::abs(a - b) / (std::abs(b) + 1e-8);
        if (!(e <= worst)) {
          worst = e;
          which = std::string(kMetrics[static_cast<size_t>(k)].name) + "[" + std::to_string(c) + "]";
        }
      }
    }
    std::printf("| %s | %.0e | %.0f | %.1e | %s |\n", stepper, tol, m.at(kSteps), worst, which.c_str());
  }
  return 0;
}
