// Google Benchmark suite of bipedmc (results/performance.md, "Benchmarks"):
//  * the model at one DSP state: D and H + G, the reduced dynamics (B, C), lambda;
//  * one closed-loop right-hand side (plant + controller) and the controller alone;
//  * one closed-loop sample with its metrics (nominal and paper case, a campaign sample),
//    also with Radau IIA-5 (BM_SampleStepper) for the ratio against dopri5 in the same run;
//  * campaign throughput (paper study, 64 samples, HDF5 included) with 1 and 2 threads;
//  * the HDF5 cost per sample of CampaignFile::write_samples.
//
// Every benchmark reports "allocs": heap allocations (malloc, calloc, realloc, which
// includes operator new, Eigen's dynamic matrices and HDF5) per iteration, counted by
// the interposed allocator below.
//
// The studies are the real files studies/nominal.toml and studies/paper.toml.  A setup
// that fails (unreadable study, unreachable state) throws, so the benchmark crashes.

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "control/sliding_mode_controller.hpp"
#include "io/study_file.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/dynamics.hpp"
#include "model/kinematics.hpp"
#include "sim/closed_loop.hpp"
#include "sim/fast_path_switches.hpp"
#include "sim/fused_closed_loop.hpp"
#include "sim/fused_hold.hpp"
#include "sim/fused_recorder.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/lanes.hpp"
#include "sim/radau5.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

#include "../fused_loop.hpp"
#include "../metric_accuracy.hpp"

// ---------------------------------------------------------------------------------------
// Heap allocation counter.  glibc lets a program replace malloc, free, calloc and realloc;
// these forward to glibc's own allocator (__libc_*), so memory from memalign and friends,
// which glibc still serves, is released correctly by free.  One relaxed atomic increment
// per allocation.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<long> g_allocations{0};
} // namespace

extern "C" {
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void free(void* p) {
  __libc_free(p);
}
}

namespace {

using namespace bipedmc;

/// Reports the allocations made between construction and report() per iteration.
class AllocationCounter {
public:
  AllocationCounter() : start_(g_allocations.load()) {}
  void report(benchmark::State& state) const {
    state.counters["allocs"] = benchmark::Counter(static_cast<double>(g_allocations.load() - start_),
                                                  benchmark::Counter::kAvgIterations);
  }

private:
  long start_;
};

/// The committed study with the baseline integrator of issue #13's targets, dopri5 at 1e-7
/// with the reference right-hand side (the studies' integrator before the fast path became
/// theirs): every BM_* below that does not say otherwise measures that path, and
/// BM_SampleDefault the study as committed (the default integrator).
StudyConfig study(const char* name) {
  return with_previous_integrator(load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + name + ".toml"));
}

/// A unique file name in the temporary directory, removed (with its ".tmp") on destruction.
class TempFile {
public:
  explicit TempFile(const std::string& tag)
      : path_((std::filesystem::temp_directory_path() /
               ("bipedmc_bench_" + std::to_string(::getpid()) + "_" + tag + ".h5"))
                  .string()) {
    remove();
  }
  ~TempFile() { remove(); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

private:
  void remove() const {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
    std::filesystem::remove(path_ + ".tmp", ec);
  }
  std::string path_;
};

/// The paper's closed loop (Table 1 plant, controller model +40 % m, I, +10 % l, d) at the
/// DSP state on the reference at t = 0.05 s, with zero tracking error.
struct DspState {
  static constexpr double kTime = 0.05;
  SimulationSetup setup;
  SlidingModeController controller;
  ClosedLoop loop;
  ReferencePoint ref;
  Vec5 theta, theta_dot;
  State x{};

  DspState()
      : setup(make_paper_setup()), controller(setup.estimate, setup.controller),
        loop(setup.plant, controller, setup.reference), ref(setup.reference.at(kTime)) {
    const InverseKinematics ik = inverse_kinematics(setup.plant.params, ref.p);
    if (ik.status != KinematicStatus::kOk) {
      throw std::runtime_error(std::string("reference at t = 0.05 s: ") + to_string(ik.status));
    }
    theta = ik.theta;
    theta_dot = joint_velocity(task_jacobian(setup.plant.params, theta),
                               constraint_jacobian(setup.plant.params, theta), ref.p_dot);
    for (int i = 0; i < kNumCoords; ++i) {
      x[kStateP + i] = ref.p[i];
      x[kStatePdot + i] = ref.p_dot[i];
      x[kStateEint + i] = 0.0;
    }
  }
  ControllerInput controller_input() const { return {theta, theta_dot, ref.p, ref.p_dot, Vec3::Zero(), ref}; }

  static SimulationSetup make_paper_setup() {
    const StudyConfig s = study("paper");
    return make_setup(s, s.perturbation.mode, s.perturbation.errors);
  }
};

const DspState& dsp_state() {
  static const DspState state;
  return state;
}

// ---------------------------------------------------------------------------------------
// Model at one DSP state (the plant, Table 1).

void BM_MassMatrixAndBias(benchmark::State& state) {
  const DspState& s = dsp_state();
  const AllocationCounter allocs;
  for (auto _ : state) {
    Mat5 D = mass_matrix(s.setup.plant, s.theta);
    Vec5 h = bias_forces(s.setup.plant, s.theta, s.theta_dot);
    benchmark::DoNotOptimize(D);
    benchmark::DoNotOptimize(h);
  }
  allocs.report(state);
}
BENCHMARK(BM_MassMatrixAndBias);

void BM_ReducedDynamics(benchmark::State& state) {
  const DspState& s = dsp_state();
  ReducedDynamics rd;
  const AllocationCounter allocs;
  for (auto _ : state) {
    evaluate_reduced_dynamics(s.setup.plant, s.theta, s.theta_dot, rd);
    benchmark::DoNotOptimize(rd);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_ReducedDynamics);

void BM_ConstraintForce(benchmark::State& state) {
  const DspState& s = dsp_state();
  ReducedDynamics rd;
  evaluate_reduced_dynamics(s.setup.plant, s.theta, s.theta_dot, rd);
  ControllerWorkspace cws;
  ControllerOutput out;
  s.controller.compute(s.controller_input(), cws, out);
  const AllocationCounter allocs;
  for (auto _ : state) {
    Vec2 lambda = constraint_force(rd, s.ref.p_dot, out.T);
    benchmark::DoNotOptimize(lambda);
  }
  allocs.report(state);
}
BENCHMARK(BM_ConstraintForce);

// ---------------------------------------------------------------------------------------
// Closed loop at the same state (paper case: the controller's model is perturbed).

void BM_ClosedLoopRhs(benchmark::State& state) {
  const DspState& s = dsp_state();
  LoopWorkspace ws;
  State dxdt{};
  const AllocationCounter allocs;
  for (auto _ : state) {
    s.loop.rhs(s.x, dxdt, DspState::kTime, ws);
    benchmark::DoNotOptimize(dxdt);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_ClosedLoopRhs);

/// The fused right-hand side (sim/fused_closed_loop.hpp) at the same state as
/// BM_ClosedLoopRhs: the ratio of the two medians is what results/performance.md reports.
void BM_FusedClosedLoopRhs(benchmark::State& state) {
  const DspState& s = dsp_state();
  const FusedClosedLoop fused(s.loop);
  LoopWorkspace ws;
  State dxdt{};
  if (!fused.fused_rhs(s.x, dxdt, DspState::kTime)) throw std::runtime_error("fast path refused the state");
  const AllocationCounter allocs;
  for (auto _ : state) {
    fused.rhs(s.x, dxdt, DspState::kTime, ws);
    benchmark::DoNotOptimize(dxdt);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_FusedClosedLoopRhs);

/// range(0) = n states near the DSP state of BM_FusedClosedLoopRhs (p off by 1e-4 i, t by
/// 1e-4 i, as the stages of a Radau step), all on the fast path.
struct NearbyStates {
  State x[FusedClosedLoop::kBatchLanes], dxdt[FusedClosedLoop::kBatchLanes];
  double t[FusedClosedLoop::kBatchLanes];
  explicit NearbyStates(const DspState& s) {
    for (int i = 0; i < FusedClosedLoop::kBatchLanes; ++i) {
      x[i] = s.x;
      for (int c = 0; c < kNumCoords; ++c)
        x[i][static_cast<size_t>(kStateP + c)] += 1e-4 * i;
      t[i] = DspState::kTime + 1e-4 * i;
    }
  }
};

/// n fused_rhs calls, one state after the other: the baseline of BM_FusedRhsBatch.
void BM_FusedRhsScalar(benchmark::State& state) {
  const DspState& s = dsp_state();
  const FusedClosedLoop fused(s.loop);
  NearbyStates v(s);
  const int n = static_cast<int>(state.range(0));
  for (int i = 0; i < n; ++i)
    if (!fused.fused_rhs(v.x[i], v.dxdt[i], v.t[i])) throw std::runtime_error("fast path refused a state");
  const AllocationCounter allocs;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i)
      fused.fused_rhs(v.x[i], v.dxdt[i], v.t[i]);
    benchmark::DoNotOptimize(v.dxdt);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_FusedRhsScalar)->Arg(1)->Arg(3)->Arg(4);

/// The same n states in one fused_rhs_batch call (the lanes of sim/lanes.hpp).
void BM_FusedRhsBatch(benchmark::State& state) {
  const DspState& s = dsp_state();
  const FusedClosedLoop fused(s.loop);
  NearbyStates v(s);
  const int n = static_cast<int>(state.range(0));
  if (fused.fused_rhs_batch(v.x, v.dxdt, v.t, n) != (1u << n) - 1u)
    throw std::runtime_error("fast path refused a state");
  const AllocationCounter allocs;
  for (auto _ : state) {
    fused.fused_rhs_batch(v.x, v.dxdt, v.t, n);
    benchmark::DoNotOptimize(v.dxdt);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_FusedRhsBatch)->Arg(1)->Arg(3)->Arg(4);

/// The fused system of simulate's radau5 path with its calls counted by the number of states
/// handed over at once (1: f(t_n, y_n), the error estimate, the Jacobian's ninth column; 3: the
/// Newton stages; 4: Jacobian columns), without the tracking structure: radau5 factorizes its
/// 9 x 9 stage matrices (GeneralStageSolver, the solver before issue #13's step 6).
struct CountingBatchSystem {
  CountingBatchSystem(const FusedClosedLoop& f, LoopWorkspace& w,
                      std::array<long, FusedClosedLoop::kBatchLanes + 1>& c)
      : fused(f), ws(w), calls(c) {}
  const FusedClosedLoop& fused;
  LoopWorkspace& ws;
  std::array<long, FusedClosedLoop::kBatchLanes + 1>& calls;
  void operator()(const State& x, State& dxdt, double t) const {
    int attempted = 0;
    ++calls[1];
    fused.rhs_batch(&x, &dxdt, &t, 1, ws, &attempted);
  }
  void batch(const State* x, State* dxdt, const double* t, int n, int& attempted) const {
    ++calls[static_cast<std::size_t>(n)];
    fused.rhs_batch(x, dxdt, t, n, ws, &attempted);
  }
};

/// The same with the tracking structure declared, as simulate's system: 3 x 3 Schur complements
/// (TrackingStageSolver, src/sim/radau5_stage_solver.hpp).
struct TrackedCountingBatchSystem : CountingBatchSystem {
  using CountingBatchSystem::CountingBatchSystem;
  static constexpr int kTrackingBlock = kNumCoords;
};

/// The paper sample's integration on the default integrator (radau5, fused, 1e-10), without the
/// output rows, counting radau5's calls of the fused right-hand side by batch size, its Newton
/// iterations, Jacobians and factorizations: with the BM_FusedRhsBatch/n medians of the same run
/// they bound what lockstep batching of four samples (issue #13, item 5) could still gain, by
/// filling every lane; /general against /tracking is the stage solver's share
/// (results/performance.md, step 6).
template <class System> void BM_RadauIntegration(benchmark::State& state) {
  const StudyConfig s = with_default_integrator(study("paper"));
  const test::FusedLoop built(make_setup(s, s.perturbation.mode, s.perturbation.errors));
  const SimulationSetup& setup = built.setup;
  const FusedClosedLoop& fused = built.fused;
  const State x0 = test::on_reference(setup.reference.at(0.0));
  const ode::StepperSettings settings = stepper_settings(s.integrator);
  const ode::Grid grid{static_cast<int>(output_row_count(setup.reference.duration(), s.integrator)),
                       s.integrator.dt_output};
  LoopWorkspace ws;
  std::array<long, FusedClosedLoop::kBatchLanes + 1> calls{};
  ode::Stats stats;
  ode::Radau5Counters counters;
  for (auto _ : state) {
    calls.fill(0);
    stats = ode::Stats{};
    counters = ode::Radau5Counters{};
    System system(fused, ws, calls);
    ode::integrate_radau5(
        system, x0, settings, grid, [](const State&, double, int) {}, stats, &counters);
  }
  for (std::size_t n = 1; n < calls.size(); ++n)
    state.counters["calls_" + std::to_string(n)] = static_cast<double>(calls[n]);
  state.counters["rhs_evals"] = static_cast<double>(stats.rhs_evaluations);
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["newton"] = static_cast<double>(counters.newton_iterations);
  state.counters["jacobians"] = static_cast<double>(counters.jacobians);
  state.counters["lu"] = static_cast<double>(counters.decompositions);
}
BENCHMARK_TEMPLATE(BM_RadauIntegration, CountingBatchSystem)
    ->Name("BM_RadauIntegration/general")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RadauIntegration, TrackedCountingBatchSystem)
    ->Name("BM_RadauIntegration/tracking")
    ->Unit(benchmark::kMillisecond);

void BM_ControllerCompute(benchmark::State& state) {
  const DspState& s = dsp_state();
  const ControllerInput in = s.controller_input();
  ControllerWorkspace ws;
  ControllerOutput out;
  const AllocationCounter allocs;
  for (auto _ : state) {
    s.controller.compute(in, ws, out);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
  }
  allocs.report(state);
}
BENCHMARK(BM_ControllerCompute);

// ---------------------------------------------------------------------------------------
// One closed-loop sample, metrics included.

void report_sample(benchmark::State& state, const SimulationResult& r) {
  state.counters["rhs_evals"] = static_cast<double>(r.rhs_evaluations);
  state.counters["steps"] = static_cast<double>(r.steps);
  state.SetLabel(to_string(r.status));
}

/// One sample of study `s` per iteration: make_setup (including nu of (20) along the
/// reference), simulate, compute_metrics; allocations and the last run's counts reported.
void run_sample(benchmark::State& state, const StudyConfig& s) {
  SimulationResult r;
  SampleMetrics m;
  const AllocationCounter allocs;
  for (auto _ : state) {
    r = simulate(s);
    compute_metrics(r, m);
    benchmark::DoNotOptimize(m);
  }
  allocs.report(state);
  report_sample(state, r);
}

/// fn on the four studies of the sample benchmarks, one BENCHMARK_CAPTURE each (fn/nominal,
/// fn/paper, fn/paper_friction_optimal, fn/paper_min_actuator_torque), in milliseconds.
#define BIPEDMC_BENCHMARK_STUDIES(fn)                                                                        \
  BENCHMARK_CAPTURE(fn, nominal, "nominal")->Unit(benchmark::kMillisecond);                                  \
  BENCHMARK_CAPTURE(fn, paper, "paper")->Unit(benchmark::kMillisecond);                                      \
  BENCHMARK_CAPTURE(fn, paper_friction_optimal, "paper_friction_optimal")->Unit(benchmark::kMillisecond);    \
  BENCHMARK_CAPTURE(fn, paper_min_actuator_torque, "paper_min_actuator_torque")->Unit(benchmark::kMillisecond)

/// The study's own perturbation (nominal: none; paper: +40 % m, I, +10 % l, d):
/// make_setup (including nu of (20) along the reference), simulate, compute_metrics.
void BM_Sample(benchmark::State& state, const char* name) {
  const StudyConfig s = study(name);
  run_sample(state, s);
}
BIPEDMC_BENCHMARK_STUDIES(BM_Sample);

/// The same sample with another stepper and tolerance (abs = rel): the paper case with
/// Radau IIA-5 against dopri5 at the study's 1e-7 (BM_Sample/paper) in the same run; the
/// ratio of the two medians is what results/performance.md reports.
void BM_SampleStepper(benchmark::State& state, const char* name, const char* stepper, double tol) {
  StudyConfig s = study(name);
  s.integrator.stepper = stepper;
  s.integrator.abs_tol = s.integrator.rel_tol = tol;
  run_sample(state, s);
}
BENCHMARK_CAPTURE(BM_SampleStepper, paper_radau5_1e7, "paper", "radau5", 1e-7)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleStepper, paper_radau5_1e9, "paper", "radau5", 1e-9)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleStepper, paper_radau5_1e11, "paper", "radau5", 1e-11)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleStepper, nominal_radau5_1e7, "nominal", "radau5", 1e-7)
    ->Unit(benchmark::kMillisecond);

/// The study's sample with integrator.rhs = "fused" (BM_Sample with the fused right-hand side
/// and, since step 7 of results/performance.md, the fused output rows).
void BM_SampleFused(benchmark::State& state, const char* name, const char* stepper, double tol) {
  StudyConfig s = study(name);
  s.integrator.rhs = "fused";
  if (stepper != nullptr) {
    s.integrator.stepper = stepper;
    s.integrator.abs_tol = s.integrator.rel_tol = tol;
  }
  run_sample(state, s);
}
BENCHMARK_CAPTURE(BM_SampleFused, nominal, "nominal", nullptr, 0.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleFused, paper, "paper", nullptr, 0.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleFused, paper_friction_optimal, "paper_friction_optimal", nullptr, 0.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleFused, paper_min_actuator_torque, "paper_min_actuator_torque", nullptr, 0.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleFused, paper_radau5_1e9, "paper", "radau5", 1e-9)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleFused, paper_radau5_1e11, "paper", "radau5", 1e-11)->Unit(benchmark::kMillisecond);

/// make_setup alone (the models and the design of alpha from (21)), paper case.
void BM_MakeSetup(benchmark::State& state) {
  const StudyConfig s = study("paper");
  const AllocationCounter allocs;
  for (auto _ : state) {
    SimulationSetup setup = make_setup(s, s.perturbation.mode, s.perturbation.errors);
    benchmark::DoNotOptimize(setup);
  }
  allocs.report(state);
}
BENCHMARK(BM_MakeSetup)->Unit(benchmark::kMillisecond);

/// make_setup with integrator.rhs = "fused": nu of (20) along the reference from the fused
/// model's C_hat (sim/fused_model.hpp), same study and errors as BM_MakeSetup.
void BM_MakeSetupFused(benchmark::State& state) {
  StudyConfig s = study("paper");
  s.integrator.rhs = "fused";
  const AllocationCounter allocs;
  for (auto _ : state) {
    SimulationSetup setup = make_setup(s, s.perturbation.mode, s.perturbation.errors);
    benchmark::DoNotOptimize(setup);
  }
  allocs.report(state);
}
BENCHMARK(BM_MakeSetupFused)->Unit(benchmark::kMillisecond);

/// Sample 0 of the paper campaign (1000 samples, Latin hypercube): what a campaign worker does.
void BM_EvaluateSample(benchmark::State& state) {
  const StudyConfig s = study("paper");
  const Sampler sampler(s.campaign.design, s.uncertainty, s.campaign.samples, s.campaign.seed);
  const auto v = sampler.sample(0);
  std::string message;
  SampleMetrics m;
  const AllocationCounter allocs;
  for (auto _ : state) {
    m = evaluate_sample(s, v, message);
    benchmark::DoNotOptimize(m);
  }
  allocs.report(state);
  state.counters["rhs_evals"] = m.at(kRhsEvaluations);
  state.counters["steps"] = m.at(kSteps);
  state.SetLabel(to_string(m.status));
}
BENCHMARK(BM_EvaluateSample)->Unit(benchmark::kMillisecond);

/// The study's sample with the default integrator (IntegratorConfig{}: radau5, fused
/// right-hand side, 1e-10, Jacobian rate and Newton tolerance 0.03 -- the fast path of issue
/// #13, what the committed studies use), against the baseline dopri5 1e-7 (BM_Sample) in the
/// same run.
void BM_SampleDefault(benchmark::State& state, const char* name) {
  const StudyConfig s = with_default_integrator(study(name));
  run_sample(state, s);
}
BIPEDMC_BENCHMARK_STUDIES(BM_SampleDefault);

/// BM_SampleDefault with RADAU5's own stopping tolerance of the Newton iteration instead of the
/// default newton_tolerance (0.03): the baseline of that default (results/performance.md, step 6).
void BM_SampleDefaultRadau5Newton(benchmark::State& state, const char* name) {
  StudyConfig s = with_default_integrator(study(name));
  s.integrator.newton_tolerance = ode::radau5::own_newton_tolerance(s.integrator.rel_tol);
  run_sample(state, s);
}
BENCHMARK_CAPTURE(BM_SampleDefaultRadau5Newton, paper, "paper")->Unit(benchmark::kMillisecond);

/// BM_SampleDefault with radau5 evaluating the fused right-hand side one state at a time
/// (set_fused_batching(false)): the baseline of the batches (the same sample, bit for bit).
void BM_SampleDefaultScalar(benchmark::State& state, const char* name) {
  const StudyConfig s = with_default_integrator(study(name));
  set_fused_batching(false);
  run_sample(state, s);
  set_fused_batching(true);
}
/// BM_SampleDefault with the output rows recorded by the reference ClosedLoop::evaluate
/// (set_fused_rows(false), the default before step 7 of results/performance.md): the baseline
/// of the fused rows (the same trajectory, rows equal to rounding).
void BM_SampleDefaultReferenceRows(benchmark::State& state, const char* name) {
  const StudyConfig s = with_default_integrator(study(name));
  set_fused_rows(false);
  run_sample(state, s);
  set_fused_rows(true);
}
BIPEDMC_BENCHMARK_STUDIES(BM_SampleDefaultReferenceRows);

/// One output row of the paper sample at a state near the reference: the reference recorder
/// (ClosedLoop::evaluate and the diagnostics, /0) against the fused one (/1).
void BM_RecorderRow(benchmark::State& state) {
  const StudyConfig st = with_default_integrator(study("paper"));
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  const double t = 0.05;
  const State x = test::on_reference(built.setup.reference.at(t), 1e-3);
  SimulationResult r;
  LoopWorkspace ws;
  BipedRecorder reference(built.loop, ws, r, 1);
  FusedRecorder fused(built.fused, reference);
  const AllocationCounter allocs;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      reference(x, t, 0);
    } else {
      fused(x, t, 0);
    }
    benchmark::DoNotOptimize(r.delta_D.data());
  }
  allocs.report(state);
}
BENCHMARK(BM_RecorderRow)->Arg(0)->Arg(1);

/// 512 pairs of operands of the switching function tanh(alpha s) and of the torso's angle.
std::vector<double> elementary_operands(double scale) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, scale);
  std::vector<double> v(1024);
  for (double& x : v)
    x = normal(rng);
  return v;
}

/// tanh of a pair of doubles: libm lane by lane (/0, the lanes' function before step 7 and the
/// reference model's) against SLEEF's SSE2 u35 (/1, lanes::tanh).  Time per 512 pairs.
void BM_TanhPairs(benchmark::State& state) {
  const std::vector<double> v = elementary_operands(2.0);
  for (auto _ : state) {
    for (std::size_t i = 0; i < v.size(); i += 2) {
      lanes::D2 r;
      if (state.range(0) == 0) {
        r[0] = std::tanh(v[i]);
        r[1] = std::tanh(v[i + 1]);
      } else {
        r = lanes::tanh(lanes::D2{v[i], v[i + 1]});
      }
      benchmark::DoNotOptimize(r);
    }
  }
}
BENCHMARK(BM_TanhPairs)->Arg(0)->Arg(1);

/// sin and cos of a pair: libm's sin and cos lane by lane (/0) against SLEEF's sincos (/1).
void BM_SincosPairs(benchmark::State& state) {
  const std::vector<double> v = elementary_operands(0.3);
  for (auto _ : state) {
    for (std::size_t i = 0; i < v.size(); i += 2) {
      lanes::D2 s, c;
      if (state.range(0) == 0) {
        s[0] = std::sin(v[i]);
        s[1] = std::sin(v[i + 1]);
        c[0] = std::cos(v[i]);
        c[1] = std::cos(v[i + 1]);
      } else {
        lanes::sincos(lanes::D2{v[i], v[i + 1]}, s, c);
      }
      benchmark::DoNotOptimize(s);
      benchmark::DoNotOptimize(c);
    }
  }
}
BENCHMARK(BM_SincosPairs)->Arg(0)->Arg(1);

BIPEDMC_BENCHMARK_STUDIES(BM_SampleDefaultScalar);

/// The sampled-data loop (issue #33; results/performance.md, "Issue #33"): one sample of
/// results/implementation_1khz/paper_1khz_tuned.toml (its own perturbation, 1 kHz) on the path
/// before (`fused` false: the study as committed, reference right-hand side and Cash-Karp 5(4)
/// at its 1e-7) and on the fused path (rhs = "fused" and the default hold stepper,
/// sampled_stepper; the same tolerance), against BM_SampleDefault/paper in the same run.
/// Variants: the study as it is; with 20-bit encoders, differenced velocity and a torque limit
/// of 120 N m (the second 1 kHz study); at 5 kHz.
void BM_SampledSample(benchmark::State& state, const char* variant, bool fused) {
  StudyConfig s =
      load_study(std::string(BIPEDMC_SOURCE_DIR) + "/results/implementation_1khz/paper_1khz_tuned.toml");
  if (std::string(variant) == "sensing") {
    s.implementation.encoder_counts = Vec5::Constant(1 << 20);
    s.implementation.velocity = SensedVelocity::kDifference;
    s.implementation.torque_limit << 0, 120, 120, 120, 120, 120;
  } else if (std::string(variant) == "5khz") {
    s.implementation.control_rate = 5000.0;
  }
  if (fused) {
    s.integrator.rhs = "fused";
    s.integrator.stepper = IntegratorConfig{}.stepper; // the hold's default pair
  }
  run_sample(state, s);
}
BENCHMARK_CAPTURE(BM_SampledSample, 1khz_before, "1khz", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledSample, 1khz_fused, "1khz", true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledSample, 1khz_sensing_before, "sensing", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledSample, 1khz_sensing_fused, "sensing", true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledSample, 5khz_before, "5khz", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledSample, 5khz_fused, "5khz", true)->Unit(benchmark::kMillisecond);

/// One right-hand side of the hold intervals at a state near the reference of the paper_1khz_tuned
/// sample, a lagged actuator in play: the reference ClosedLoop::rhs with the hold (/0) against
/// FusedHoldPlant::rhs (/1).
void BM_HoldRhs(benchmark::State& state) {
  StudyConfig st =
      load_study(std::string(BIPEDMC_SOURCE_DIR) + "/results/implementation_1khz/paper_1khz_tuned.toml");
  st.implementation.actuator_lag = 1e-3;
  const test::FusedLoop built(make_setup(st, st.perturbation.mode, st.perturbation.errors));
  const FusedHoldPlant hold(built.loop);
  const double t = 0.05;
  const State x = test::on_reference(built.setup.reference.at(t), 1e-3);
  ActuatorSegment seg;
  seg.lag = 1e-3;
  seg.t0 = t - 5e-4;
  seg.command << 0, 20, -10, 30, 5, -5;
  LoopWorkspace ws;
  ws.hold = &seg;
  State dxdt{};
  const bool fused = state.range(0) == 1;
  for (auto _ : state) {
    if (fused) {
      hold.rhs(x, dxdt, t, ws);
    } else {
      built.loop.rhs(x, dxdt, t, ws);
    }
    benchmark::DoNotOptimize(dxdt);
  }
}
BENCHMARK(BM_HoldRhs)->Arg(0)->Arg(1);

// ---------------------------------------------------------------------------------------
// Campaign throughput: the paper study, 64 samples, into a fresh HDF5 file each time.

/// range(1) = 1: the default integrator (the fast path) instead of the study's dopri5 1e-7.
void BM_Campaign(benchmark::State& state) {
  constexpr long kSamples = 64;
  const StudyConfig s = state.range(1) ? with_default_integrator(study("paper")) : study("paper");
  const TempFile file("campaign_" + std::to_string(state.range(0)) + "_" + std::to_string(state.range(1)));
  CampaignOptions options;
  options.out = file.path();
  options.samples = kSamples;
  options.threads = static_cast<int>(state.range(0));
  options.force = true;
  options.progress = false;
  CampaignSummary summary;
  const AllocationCounter allocs;
  for (auto _ : state) {
    summary = run_campaign(s, options);
    if (summary.done != kSamples) throw std::runtime_error("campaign incomplete");
  }
  allocs.report(state);
  state.counters["samples"] =
      benchmark::Counter(static_cast<double>(kSamples), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["failed"] = static_cast<double>(summary.failed());
}
BENCHMARK(BM_Campaign)
    ->ArgNames({"threads", "default_integrator"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------
// HDF5: write_samples of 128 synthetic rows (metrics, flush, status and messages, flush).

void BM_WriteSamples(benchmark::State& state) {
  constexpr long kBlock = 128, kBlocks = 64;
  StudyConfig s = study("paper");
  const Sampler sampler(s.campaign.design, s.uncertainty, kBlock * kBlocks, s.campaign.seed);
  const CampaignIdentity id{study_hash(s.source_text), s.campaign.seed, to_string(s.campaign.design),
                            kBlock * kBlocks};
  const TempFile path("write_samples");
  std::optional<CampaignFile> file;
  file.emplace(CampaignFile::create(path.path(), s, sampler, id, "", true));

  std::vector<SampleMetrics> rows(kBlock);
  std::vector<std::string> messages(kBlock);
  for (long r = 0; r < kBlock; ++r) {
    rows[static_cast<size_t>(r)].status = r % 16 == 0 ? SimStatus::kContactLost : SimStatus::kOk;
    for (int k = 0; k < kNumMetricValues; ++k)
      rows[static_cast<size_t>(r)].values[static_cast<size_t>(k)] = 1e-3 * static_cast<double>(r * 97 + k);
    if (r % 16 == 0)
      messages[static_cast<size_t>(r)] = "normal force -1.5 N <= 0 at the rear foot at t = 0.05 s";
  }
  long block = 0;
  const AllocationCounter allocs;
  for (auto _ : state) {
    file->write_samples((block % kBlocks) * kBlock, rows, messages);
    ++block;
  }
  allocs.report(state);
  file.reset();
  state.SetItemsProcessed(state.iterations() * kBlock);
  state.counters["per_sample"] =
      benchmark::Counter(static_cast<double>(kBlock),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_WriteSamples)->UseRealTime()->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
