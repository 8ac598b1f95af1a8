// bipedmc._core: the C++ engine for Python (pybind11).  The Python package bipedmc
// (src/python/bipedmc/__init__.py) wraps it; src/python/README.md describes the interface.
//
// What lives here: the study (parsed and written by the engine's own TOML reader and writer, so
// validation and messages are the CLI's), one simulation with its time series as NumPy views of
// the C++ result (zero copy), a campaign in memory or in a file (the engine's parallel block
// loop, GIL released, SIGINT honoured through exec/stop_signal), campaign files, the report,
// compare, design and tune.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/campaign_pipeline.hpp"
#include "app/margins.hpp"
#include "app/replay.hpp"
#include "app/synthesis_pipeline.hpp"
#include "base/errors.hpp"
#include "campaign/campaign_block.hpp"
#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/progress.hpp"
#include "campaign/status_counts.hpp"
#include "campaign/worst_case_phase.hpp"
#include "config/study_config.hpp"
#include "config/study_equality.hpp"
#include "control/lyapunov_design.hpp"
#include "design/gain_design.hpp"
#include "exec/build_info.hpp"
#include "exec/stop_signal.hpp"
#include "exec/thread_count.hpp"
#include "io/damage_note.hpp"
#include "io/hdf5_file.hpp"
#include "io/simulation_writer.hpp"
#include "io/study_file.hpp"
#include "io/study_schema.hpp"
#include "io/study_writer.hpp"
#include "python/schema_list.hpp"
#include "report/compare.hpp"
#include "report/report_json.hpp"
#include "report/report_markdown.hpp"
#include "report/robustness_report.hpp"
#include "requirements/requirements.hpp"
#include "sim/simulate.hpp"
#include "tune/tune_sweep.hpp"
#include "uq/sampling.hpp"

namespace py = pybind11;

namespace bipedmc::python {
namespace {

// ---------------------------------------------------------------------------------------
// Errors

/// Raised by Python for a file operation the engine refuses (exists without force, resume of
/// another campaign): bipedmc.RefusedError, a RuntimeError.
PyObject* g_refused = nullptr;

/// Raises KeyboardInterrupt (SIGINT) or SystemExit-free RuntimeError (SIGTERM) for a run that the
/// stop flag ended; nothing when it ran to the end.
void raise_if_stopped(int signal, const std::string& what) {
  if (signal == 0) return;
  if (signal == SIGINT) {
    PyErr_SetString(PyExc_KeyboardInterrupt, what.c_str());
  } else {
    PyErr_SetString(PyExc_RuntimeError, (what + " (signal " + std::to_string(signal) + ")").c_str());
  }
  throw py::error_already_set();
}

/// A long run with the GIL released and SIGINT / SIGTERM routed to g_stop_signal: Python's own
/// handler cannot run while C++ holds the thread, so the engine's stop flag takes the signal and
/// the caller raises KeyboardInterrupt once the samples in flight are done.
template <class F> auto stoppable(F&& f) {
  py::gil_scoped_release release;
  const StopSignalGuard signals;
  return f();
}

/// stoppable(f) for a run whose search ends on a stop request by throwing SearchInterrupted
/// (campaign phases, margins): KeyboardInterrupt (SIGINT) or RuntimeError once it stopped,
/// saying `what`.
template <class F> void stoppable_search(F&& f, const std::string& what) {
  int signal = 0;
  stoppable([&] {
    try {
      f();
    } catch (const SearchInterrupted& e) {
      signal = e.signal();
    }
    return 0;
  });
  raise_if_stopped(signal, what);
}

// ---------------------------------------------------------------------------------------
// Arrays

/// A NumPy view of `rows` x `cols` doubles owned by `owner` (kept alive by the array).
py::array_t<double> view(const double* data, Eigen::Index rows, Eigen::Index cols, bool matrix,
                         const py::object& owner) {
  const auto item = static_cast<py::ssize_t>(sizeof(double));
  if (!matrix)
    return py::array_t<double>(std::vector<py::ssize_t>{rows}, std::vector<py::ssize_t>{item}, data, owner);
  return py::array_t<double>(std::vector<py::ssize_t>{rows, cols},
                             std::vector<py::ssize_t>{cols * item, item}, data, owner);
}

template <int N> py::array_t<double> vec(const Eigen::Matrix<double, N, 1>& v) {
  py::array_t<double> a(N);
  std::copy(v.data(), v.data() + N, a.mutable_data());
  return a;
}

py::array_t<double> matrix_copy(const std::vector<double>& values, long rows, long cols, bool matrix) {
  py::array_t<double> a = matrix ? py::array_t<double>(std::vector<py::ssize_t>{rows, cols})
                                 : py::array_t<double>(std::vector<py::ssize_t>{rows});
  if (!values.empty()) std::copy(values.begin(), values.end(), a.mutable_data());
  return a;
}

// ---------------------------------------------------------------------------------------
// Simulation

/// One trajectory series of SimulationResult (the /trajectory/ datasets of a simulate file).
struct SeriesInfo {
  const char* name;
  const char* units;
  const char* columns; ///< "links", "actuators", "coords", "xy" or "" (a vector of N)
  const double* (*data)(const SimulationResult&);
  Eigen::Index (*cols)(const SimulationResult&);
  double* (*resize)(SimulationResult&, Eigen::Index rows, Eigen::Index cols);
};

template <auto Member> SeriesInfo series(const char* name, const char* units, const char* columns) {
  return {name,
          units,
          columns,
          [](const SimulationResult& r) { return (r.*Member).data(); },
          [](const SimulationResult& r) { return static_cast<Eigen::Index>((r.*Member).cols()); },
          [](SimulationResult& r, Eigen::Index rows, Eigen::Index cols) {
            auto& m = r.*Member;
            if constexpr (std::decay_t<decltype(m)>::ColsAtCompileTime == 1)
              m.resize(rows);
            else
              m.resize(rows, cols);
            return m.data();
          }};
}

const std::vector<SeriesInfo>& trajectory_series() {
  static const std::vector<SeriesInfo> list = {
      series<&SimulationResult::t>("t", "s", ""),
      series<&SimulationResult::theta>("theta", "rad", "links"),
      series<&SimulationResult::theta_dot>("theta_dot", "rad/s", "links"),
      series<&SimulationResult::theta_ddot>("theta_ddot", "rad/s^2", "links"),
      series<&SimulationResult::T>("T", "N m", "links"),
      series<&SimulationResult::tau>("tau", "N m", "actuators"),
      series<&SimulationResult::p>("p", "m, m, rad", "coords"),
      series<&SimulationResult::p_dot>("p_dot", "m/s, m/s, rad/s", "coords"),
      series<&SimulationResult::p_ref>("p_ref", "m, m, rad", "coords"),
      series<&SimulationResult::p_dot_ref>("p_dot_ref", "m/s, m/s, rad/s", "coords"),
      series<&SimulationResult::e>("e", "m, m, rad", "coords"),
      series<&SimulationResult::s>("s", "m/s, m/s, rad/s", "coords"),
      series<&SimulationResult::lambda>("lambda", "N", "xy"),
      series<&SimulationResult::grf_rear>("grf_rear", "N", "xy"),
      series<&SimulationResult::grf_front>("grf_front", "N", "xy"),
      series<&SimulationResult::mu_required>("mu_required", "1", ""),
      series<&SimulationResult::mu_com_bound>("mu_com_bound", "1", ""),
      series<&SimulationResult::delta_D>("delta_D", "N m", "links"),
      series<&SimulationResult::C_delta_D>("C_delta_D", "m/s^2, m/s^2, rad/s^2", "coords"),
      series<&SimulationResult::switching_gain>("switching_gain", "m/s^2, m/s^2, rad/s^2", "coords"),
      series<&SimulationResult::K_diag>("K_diag", "1", "coords"),
      series<&SimulationResult::K_coupling>("K_coupling", "m/s^2, m/s^2, rad/s^2", "coords"),
  };
  return list;
}

/// A simulation: the study it ran (for a replay, with the sample's perturbation and initial
/// error) and its result.  Python's Simulation object holds one and views its arrays.
struct SimulationHolder {
  /// The study as it ran and its result; for a replay of a campaign point also where it came
  /// from (app/replay.hpp), which write() stores as the CLI's replay attributes.
  Replay run;
  bool has_metrics = true; ///< false for a file that lacks a series the metrics need
  SampleMetrics metrics;
};

py::dict metrics_dict(const SampleMetrics& m) {
  py::dict out;
  for (int k = 0; k < kNumMetrics; ++k) {
    const MetricInfo& info = kMetrics[static_cast<size_t>(k)];
    if (info.cols == 1) {
      out[info.name] = m.at(static_cast<Metric>(k));
    } else {
      py::array_t<double> a(info.cols);
      for (int c = 0; c < info.cols; ++c)
        a.mutable_data()[c] = m.at(static_cast<Metric>(k), c);
      out[info.name] = a;
    }
  }
  return out;
}

std::shared_ptr<SimulationHolder> run_simulation(const StudyConfig& study,
                                                 const std::optional<std::vector<double>>& perturbation,
                                                 std::optional<long> sample, long samples,
                                                 std::optional<unsigned long long> seed) {
  if (perturbation && sample) throw py::value_error("simulate: give perturbation or sample, not both");
  if (perturbation && perturbation->size() != static_cast<size_t>(kNumSampled))
    throw py::value_error("simulate: perturbation must have " + std::to_string(kNumSampled) +
                          " values (a row of the campaign's perturbation table), got " +
                          std::to_string(perturbation->size()));
  auto h = std::make_shared<SimulationHolder>();
  {
    py::gil_scoped_release release;
    if (sample) {
      // Replay of campaign sample i, as `bipedmc simulate --sample i [--samples N] [--seed S]`:
      // its values, implementation factors and sensing noise (app/replay.hpp).
      h->run = replay_study_sample(study, *sample, samples,
                                   seed ? std::optional<std::uint64_t>(*seed) : std::nullopt);
    } else if (perturbation) {
      std::array<double, kNumSampled> v{};
      std::copy(perturbation->begin(), perturbation->end(), v.begin());
      h->run = replay_values(study, v, seed ? *seed : study.campaign.seed); // app/replay.hpp
    } else {
      h->run = replay_study(study, seed ? *seed : study.campaign.seed); // app/replay.hpp
    }
    compute_metrics(h->run.result, h->metrics);
  }
  return h;
}

/// Campaign point `sample` or the stored worst point of objective `worst` of a campaign, as
/// `bipedmc simulate --from FILE --sample i | --worst NAME` (app/replay.hpp).
std::shared_ptr<SimulationHolder> replay_campaign_point(const CampaignData& d, long sample,
                                                        const std::string& worst) {
  auto h = std::make_shared<SimulationHolder>();
  py::gil_scoped_release release;
  h->run = replay_point(d, ReplayRequest{sample, worst});
  compute_metrics(h->run.result, h->metrics);
  return h;
}

std::string shape_text(const std::vector<hsize_t>& shape) {
  if (shape.empty()) return "scalar";
  std::string out;
  for (hsize_t d : shape)
    out += (out.empty() ? "" : " x ") + std::to_string(d);
  return out;
}

/// A simulate file read back: the study stored in it, the status and every trajectory series.
std::shared_ptr<SimulationHolder> load_simulation(const std::string& path) {
  auto h = std::make_shared<SimulationHolder>();
  H5File f = H5File::open(path);
  note_damage_unchecked(f);
  const H5Group root = f.root();
  // A file is untrusted input (issue #31): what indexes anything is checked first, a problem
  // is a ValueError naming the file and dataset.
  const auto refuse = [&path](const std::string& where, const std::string& what) {
    throw InputError(path + ": " + where + ": " + what + " (not a simulate file bipedmc writes: damaged?)");
  };
  if (root.has_attribute("kind"))
    refuse("/@kind", "a " + root.read_string_attribute("kind") +
                         " file: bipedmc.load reads campaign and simulate files");
  h->run.study = parse_study(root.read_string_attribute("study_text"), path);
  h->run.study.source_path = root.read_string_attribute("study_path");
  const std::int64_t code = root.read_int_attribute("status_code");
  if (code < 0 || code >= kNumSimStatus)
    refuse("/@status_code", "code " + std::to_string(code) + " is not one of the " +
                                std::to_string(kNumSimStatus) + " status codes");
  h->run.result.status = static_cast<SimStatus>(code);
  h->run.result.message = root.read_string_attribute("message");
  h->run.result.steps = root.read_int_attribute("steps");
  h->run.result.rhs_evaluations = root.read_int_attribute("rhs_evaluations");
  h->run.result.wall_time = root.read_double_attribute("wall_time");
  const H5Group trajectory = root.open_group("trajectory");
  std::optional<std::size_t> steps; // the rows of every series: those of the first one read
  for (const SeriesInfo& s : trajectory_series()) {
    if (!trajectory.contains(s.name)) {
      h->has_metrics = false;
      continue;
    }
    const H5Array<double> a = trajectory.read_doubles(s.name);
    const std::string set = s.columns;
    const std::size_t want = set.empty() ? 1 : set == "xy" ? 2 : column_names(s.columns).size();
    const std::string where = std::string("/trajectory/") + s.name;
    if (a.shape.empty() || a.shape.size() > 2 || (set.empty() && a.shape.size() != 1) ||
        (!set.empty() && (a.shape.size() != 2 || a.cols() != want)))
      refuse(where,
             "shape " + shape_text(a.shape) + ", not N" + (set.empty() ? "" : " x " + std::to_string(want)));
    if (!steps) steps = a.rows();
    if (a.rows() != *steps)
      refuse(where, std::to_string(a.rows()) + " rows, not the " + std::to_string(*steps) + " of the others");
    const auto rows = static_cast<Eigen::Index>(a.rows());
    const auto cols = static_cast<Eigen::Index>(a.cols());
    double* out = s.resize(h->run.result, rows, cols);
    std::copy(a.values.begin(), a.values.end(), out);
  }
  // The gains the run used (alpha resolved through (21)) and nu of (20), as stored.
  const H5Group controller = root.open_group("controller");
  h->run.result.controller = h->run.study.controller;
  const auto read3 = [&](const char* name, Vec3& out) {
    const H5Array<double> a = controller.read_doubles(name);
    if (a.values.size() != 3)
      refuse(std::string("/controller/") + name, std::to_string(a.values.size()) + " values, not 3");
    for (int i = 0; i < 3; ++i)
      out[i] = a.values[static_cast<size_t>(i)];
  };
  read3("alpha", h->run.result.controller.alpha);
  if (controller.contains("nu")) read3("nu", h->run.result.nu);
  if (h->has_metrics) compute_metrics(h->run.result, h->metrics);
  return h;
}

// ---------------------------------------------------------------------------------------
// Campaign

/// A campaign in memory: CampaignData, whether it came from a file or from memory.
struct CampaignHolder {
  CampaignData data;
  double wall_time = 0.0;
  long computed = 0;
};

/// Samples per slice of a block: the stop flag is read between slices (compute_block runs a
/// slice to its end), so that Ctrl-C is honoured within about 4 sample times (~0.1-0.2 s),
/// not after a whole block of campaign.block samples.  Slicing changes no result: every
/// sample is a pure function of (study, sampler, index) and is written to its own row.
long slice_of(int threads) {
  return 4L * std::max(threads, 1);
}

/// Computes the pending samples k of block [first, first + pending.size()) in slices, calling
/// `commit` with each slice's BlockResult; stops between slices when a stop is requested.
template <class Commit>
void compute_sliced(const CampaignStudy& study, const Sampler& sampler, long first,
                    const std::vector<char>& pending, int threads, Progress& progress, long& computed,
                    long& failed, Commit&& commit) {
  const long n = static_cast<long>(pending.size()), slice = slice_of(threads);
  for (long k0 = 0; k0 < n && !stop_requested(); k0 += slice) {
    const long k1 = std::min(n, k0 + slice);
    const std::vector<char> part(pending.begin() + k0, pending.begin() + k1);
    if (std::find(part.begin(), part.end(), 1) == part.end()) continue;
    const BlockResult r =
        compute_block(study, sampler, first + k0, part, threads,
                      [&](long finished, long f) { progress.update(computed + finished, failed + f); });
    commit(r);
    computed += r.count();
    failed += r.failed();
    progress.update(computed, failed);
  }
}

/// The campaign of `study` without a file: the blocks of the engine's single-process driver
/// (run_campaign), computed by compute_block on `threads` threads, kept in memory.  Every row is
/// the one the CLI writes for the same (study, N, seed).
std::shared_ptr<CampaignHolder> campaign_in_memory(const StudyConfig& study, const CampaignOptions& options) {
  auto h = std::make_shared<CampaignHolder>();
  CampaignData& d = h->data;
  d.n = campaign_samples(study, options);
  const std::uint64_t seed = options.seed_given ? options.seed : study.campaign.seed;
  std::unique_ptr<Sampler> sampler;
  try {
    sampler = std::make_unique<Sampler>(study.campaign.design, study.uncertainty, d.n, seed);
  } catch (const std::invalid_argument& e) {
    throw UsageError(study.source_path + ": " + e.what());
  }
  d.id = CampaignIdentity{study_hash(study.source_text), seed, to_string(study.campaign.design), d.n};
  d.metric_layout = metric_layout();
  d.study_text = study.source_text;
  d.study_path = study.source_path;
  d.study = study;
  d.status.assign(static_cast<size_t>(d.n), kStatusPending);
  d.messages.assign(static_cast<size_t>(d.n), "");
  d.perturbation.resize(static_cast<size_t>(d.n * kNumSampled));
  d.factor_ids = sampler->varied_factors(); // /samples/implementation_factors of the file
  d.factors.reserve(static_cast<size_t>(d.n) * d.factor_ids.size());
  for (long i = 0; i < d.n; ++i) {
    const auto v = sampler->sample(i);
    std::copy(v.begin(), v.end(), d.perturbation.begin() + i * kNumSampled);
    const FactorValues f = sampler->factor_values(i);
    for (int id : d.factor_ids)
      d.factors.push_back(f[static_cast<size_t>(id)]);
  }
  for (int m = 0; m < kNumMetrics; ++m)
    d.metric[static_cast<size_t>(m)].assign(static_cast<size_t>(d.n * kMetrics[static_cast<size_t>(m)].cols),
                                            std::numeric_limits<double>::quiet_NaN());
  const int threads = thread_count(options.threads, study.campaign.threads);
  const auto start = std::chrono::steady_clock::now();
  const int signal = stoppable([&] {
    Progress progress(d.n, options.progress);
    long computed = 0, failed = 0;
    const std::vector<char> all(static_cast<size_t>(d.n), 1);
    compute_sliced(study, *sampler, 0, all, threads, progress, computed, failed, [&](const BlockResult& r) {
      for (size_t k = 0; k < r.computed.size(); ++k) {
        if (!r.computed[k]) continue;
        const size_t i = static_cast<size_t>(r.first) + k;
        d.status[i] = static_cast<std::int64_t>(r.rows[k].status);
        d.messages[i] = r.messages[k];
        for (int m = 0; m < kNumMetrics; ++m) {
          const MetricInfo& info = kMetrics[static_cast<size_t>(m)];
          for (int c = 0; c < info.cols; ++c)
            d.metric[static_cast<size_t>(m)][i * static_cast<size_t>(info.cols) + static_cast<size_t>(c)] =
                r.rows[k].at(static_cast<Metric>(m), c);
        }
      }
    });
    progress.finish(computed, failed);
    h->computed = computed;
    return g_stop_signal.load();
  });
  h->wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  raise_if_stopped(signal, "campaign interrupted after " + std::to_string(h->computed) + " of " +
                               std::to_string(d.n) +
                               " samples (nothing kept: give out= to keep them in a file)");
  d.counts = StatusCounts::of(d.status);
  d.index_rows();
  return h;
}

/// run_campaign (campaign/campaign_runner.cpp) with each block computed in slices (slice_of):
/// the same file, the same rows, a stop honoured between slices instead of between blocks.
/// Call with the stop signals routed (stoppable): a signal during the file's creation stops it.
CampaignSummary run_campaign_sliced(const CampaignStudy& study, const CampaignOptions& options) {
  CampaignRun run(study, options);
  Progress progress(run.todo(), options.progress);
  long computed = 0, failed = 0;
  for (long b : run.blocks()) {
    if (stop_requested()) break;
    compute_sliced(study, run.sampler(), b * run.block_size(), run.pending(b), run.threads(), progress,
                   computed, failed, [&](const BlockResult& r) { run.commit(r); });
  }
  progress.finish(computed, failed);
  return run.finish(g_stop_signal.load());
}

/// The CLI's `bipedmc campaign STUDY --out FILE`: the samples, then (file complete) the
/// worst-case search phase unless `search` is false; returns the file loaded.
std::shared_ptr<CampaignHolder> campaign_to_file(const StudyConfig& study, const CampaignOptions& options,
                                                 bool search) {
  const auto start = std::chrono::steady_clock::now();
  const CampaignSummary summary = stoppable([&] { return run_campaign_sliced(study, options); });
  raise_if_stopped(summary.signal, "campaign interrupted after " + std::to_string(summary.done) + " of " +
                                       std::to_string(summary.samples) +
                                       " samples; every finished sample is kept in " + options.out +
                                       ", complete it with resume=True");
  // The phases of a complete file, as `bipedmc campaign` runs them (app/campaign_pipeline.hpp):
  // the requirements stored, then the worst-case search unless search=False or stored already.
  if (summary.done == summary.samples) {
    stoppable_search(
        [&] {
          run_campaign_phases(options.out, search,
                              options.threads > 0 ? options.threads : study.campaign.threads,
                              options.progress);
        },
        "worst-case search of " + options.out +
            " interrupted; nothing of it was stored (the samples are kept)");
  }
  auto h = std::make_shared<CampaignHolder>();
  h->data = load_campaign(options.out);
  h->computed = summary.computed;
  h->wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return h;
}

/// Writes an in-memory campaign as the file the CLI writes (without the worst-case search):
/// the same layout, study, identity and rows.
void save_campaign(const CampaignHolder& h, const std::string& path, bool overwrite) {
  const CampaignData& d = h.data;
  const Sampler sampler(d.study.campaign.design, d.study.uncertainty, d.n, d.id.seed);
  CampaignFile f = CampaignFile::create(path, d.study, sampler, d.id, "", overwrite);
  std::vector<SampleMetrics> rows(static_cast<size_t>(d.n));
  std::vector<char> done(static_cast<size_t>(d.n));
  for (long i = 0; i < d.n; ++i) {
    rows[static_cast<size_t>(i)] = d.sample_metrics(i);
    done[static_cast<size_t>(i)] = d.status[static_cast<size_t>(i)] != kStatusPending;
  }
  f.write_sample_runs(0, done, rows, d.messages);
  f.set_complete(d.counts.done == d.n);
}

py::dict campaign_arrays(const std::shared_ptr<CampaignHolder>& h) {
  const CampaignData& d = h->data;
  py::dict out;
  py::array_t<std::int64_t> status(d.n);
  std::copy(d.status.begin(), d.status.end(), status.mutable_data());
  out["status"] = status;
  out["perturbation"] = matrix_copy(d.perturbation, d.n, kNumSampled, true);
  out["factors"] = matrix_copy(d.factors, d.n, static_cast<long>(d.factor_ids.size()), true);
  py::dict metrics;
  for (int m = 0; m < kNumMetrics; ++m) {
    const MetricInfo& info = kMetrics[static_cast<size_t>(m)];
    metrics[info.name] = matrix_copy(d.metric[static_cast<size_t>(m)], d.n, info.cols, info.cols > 1);
  }
  out["metrics"] = metrics;
  out["messages"] = d.messages;
  return out;
}

// ---------------------------------------------------------------------------------------
// Design and tune

py::dict design_dict(const GainDesignResult& r) {
  py::dict out;
  out["eta"] = vec(r.eta);
  out["k_min"] = r.k_min;
  out["sigma"] = vec(r.sigma);
  out["nu"] = vec(r.nu);
  out["alpha"] = vec(r.alpha);
  out["C_eta"] = vec(r.C_eta);
  out["coupling"] = vec(r.coupling);
  out["k_min_raw"] = r.k_min_raw;
  out["sigma_kept"] = r.sigma_kept;
  out["samples"] = r.samples;
  out["reference_points"] = r.reference_points;
  out["evaluations"] = r.evaluations;
  out["threads"] = r.threads;
  out["wall_time"] = r.wall_time;
  py::list worst;
  for (int q = 0; q < kNumDesignTargets; ++q) {
    const DesignWorstCase& w = r.worst[static_cast<size_t>(q)];
    py::dict row;
    row["target"] = design_target_name(q);
    row["unit"] = design_target_unit(q);
    row["sampled"] = w.sampled;
    row["sample"] = w.sample;
    row["searched"] = w.searched;
    row["improved_by_search"] = w.improved_by_search;
    row["time"] = w.time;
    row["evaluations"] = w.evaluations;
    py::array_t<double> at(kNumSampled);
    std::copy(w.at.begin(), w.at.end(), at.mutable_data());
    row["at"] = at;
    worst.append(row);
  }
  out["worst"] = worst;
  return out;
}

py::dict tune_dict(const TuneSweep& s) {
  py::dict out;
  const long g = s.size();
  py::array_t<double> scale(std::vector<py::ssize_t>{g, kNumGainFactors});
  py::array_t<double> objectives(std::vector<py::ssize_t>{g, kNumTuneObjectives});
  py::array_t<bool> pareto(g), base(g);
  for (long k = 0; k < g; ++k) {
    for (int f = 0; f < kNumGainFactors; ++f)
      scale.mutable_at(k, f) = s.gain_sets[static_cast<size_t>(k)].scale[static_cast<size_t>(f)];
    for (int o = 0; o < kNumTuneObjectives; ++o)
      objectives.mutable_at(k, o) = s.complete ? s.objectives[static_cast<size_t>(k)][static_cast<size_t>(o)]
                                               : std::numeric_limits<double>::quiet_NaN();
    pareto.mutable_at(k) = s.complete && s.pareto[static_cast<size_t>(k)];
    base.mutable_at(k) = s.gain_sets[static_cast<size_t>(k)].base;
  }
  out["factor_names"] = std::vector<std::string>(kGainFactorNames.begin(), kGainFactorNames.end());
  out["objective_names"] = std::vector<std::string>(kTuneObjectiveNames.begin(), kTuneObjectiveNames.end());
  out["objective_units"] = std::vector<std::string>(kTuneObjectiveUnits.begin(), kTuneObjectiveUnits.end());
  out["scale"] = scale;
  out["objectives"] = objectives;
  out["pareto"] = pareto;
  out["base"] = base;
  out["samples"] = s.samples;
  out["objective"] = kTuneObjectiveNames[static_cast<size_t>(s.objective)];
  out["constraints"] = describe(s.constraints);
  out["recommended"] = s.recommendation.index;
  out["closest"] = s.recommendation.closest;
  out["feasible"] = s.recommendation.feasible;
  out["reason"] = s.recommendation.reason;
  out["failed"] = s.failed;
  out["computed"] = s.computed;
  out["threads"] = s.threads;
  out["wall_time"] = s.wall_time;
  return out;
}

/// The study with new [controller] gains, as a study text of its own (what `bipedmc design
/// --output` and `bipedmc tune` write): source_text the written TOML, so that a campaign of it
/// stores exactly what it ran.
StudyConfig with_controller(const StudyConfig& study, const ControllerConfig& controller,
                            const std::string& header) {
  StudyConfig out = study;
  out.controller = controller;
  out.source_text = format_study_toml(out, header);
  out.source_path.clear();
  return out;
}

} // namespace
} // namespace bipedmc::python

PYBIND11_MODULE(_core, m) {
  using namespace bipedmc;
  using namespace bipedmc::python;
  m.doc() = "bipedmc C++ engine (use the package bipedmc, not this module)";
  m.attr("version") = kBuildVersion;
  m.attr("isa") = kBuildIsa;         // the instruction set of the build (BIPEDMC_ISA, exec/build_info.hpp)
  m.attr("commit") = build_commit(); // the git commit of the build (`bipedmc --version`)
  m.attr("libraries") = build_libraries(); // Eigen, Boost, HDF5, NLopt (and MPI) versions

  static py::exception<RefusalError> refused(m, "RefusedError", PyExc_RuntimeError);
  g_refused = refused.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DesignError& e) { // a RefusalError: the study's gains cannot be designed
      PyErr_SetString(PyExc_ValueError, (std::string("controller design: ") + e.what()).c_str());
    } catch (const RefusalError& e) { // CampaignRefused, DesignRefused, OutputExists
      PyErr_SetString(g_refused, e.what());
    } catch (const InputError& e) { // StudyError: "<file>: key '<key>': <problem>", the CLI's line
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const UsageError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  // Schema.
  m.def(
      "settings",
      [] {
        StudyConfig defaults;
        SettingListArchive archive;
        describe(archive, defaults);
        py::list out;
        for (const SettingInfo& s : archive.settings)
          out.append(py::make_tuple(s.section, s.key, s.type, s.unit, s.doc, s.range));
        py::list sections;
        for (const SectionInfo& s : archive.sections)
          sections.append(py::make_tuple(s.key, s.doc));
        return py::make_tuple(sections, out);
      },
      "(sections [(key, doc)], settings [(section, key, type, unit, doc, range)]) from describe()");
  m.def("schema_markdown", &format_study_schema, "the Markdown schema of `bipedmc schema`");
  m.def("format_toml_float", &format_toml_float);
  m.def("format_toml_string", &format_toml_string);
  m.def("sampled_names", [] { return std::vector<std::string>(kSampledNames.begin(), kSampledNames.end()); });
  m.def("status_names", [] {
    std::vector<std::string> out;
    for (int c = 0; c < kNumSimStatus; ++c)
      out.emplace_back(to_string(static_cast<SimStatus>(c)));
    return out;
  });
  m.def("status_classes", [] {
    std::vector<std::string> out;
    for (int c = 0; c < kNumSimStatus; ++c)
      out.emplace_back(failure_class(static_cast<SimStatus>(c)));
    return out;
  });
  m.def("metric_info", [] {
    py::list out;
    for (const MetricInfo& info : kMetrics) {
      const std::vector<std::string> columns = column_names(info.column_set);
      out.append(py::make_tuple(info.name, info.cols, info.units, columns, info.description));
    }
    return out;
  });
  m.def("series_info", [] {
    py::list out;
    for (const SeriesInfo& s : trajectory_series())
      out.append(py::make_tuple(s.name, s.units, s.columns));
    return out;
  });

  // Study.
  py::class_<StudyConfig>(m, "StudyConfig")
      .def_static("parse", &parse_study, py::arg("text"), py::arg("file_name"))
      .def_static("load", &load_study, py::arg("path"))
      .def(
          "toml",
          [](const StudyConfig& s, const std::string& header) { return format_study_toml(s, header); },
          py::arg("header") = "")
      .def_readwrite("source_path", &StudyConfig::source_path)
      .def_readwrite("source_text", &StudyConfig::source_text)
      .def("differences",
           [](const StudyConfig& a, const StudyConfig& b) { return setting_differences(a, b); })
      .def("copy", [](const StudyConfig& s) { return StudyConfig(s); });

  // Simulation.
  py::class_<SimulationHolder, std::shared_ptr<SimulationHolder>>(m, "SimulationHolder")
      .def_property_readonly("study", [](const SimulationHolder& h) { return h.run.study; })
      .def_property_readonly("status",
                             [](const SimulationHolder& h) { return to_string(h.run.result.status); })
      .def_property_readonly("status_code",
                             [](const SimulationHolder& h) { return static_cast<int>(h.run.result.status); })
      .def_property_readonly("message", [](const SimulationHolder& h) { return h.run.result.message; })
      .def_property_readonly("steps", [](const SimulationHolder& h) { return h.run.result.steps; })
      .def_property_readonly("rhs_evaluations",
                             [](const SimulationHolder& h) { return h.run.result.rhs_evaluations; })
      .def_property_readonly("wall_time", [](const SimulationHolder& h) { return h.run.result.wall_time; })
      .def_property_readonly("alpha",
                             [](const SimulationHolder& h) { return vec(h.run.result.controller.alpha); })
      .def_property_readonly("nu", [](const SimulationHolder& h) { return vec(h.run.result.nu); })
      .def_property_readonly("metrics",
                             [](const SimulationHolder& h) -> py::object {
                               if (!h.has_metrics) return py::none();
                               return metrics_dict(h.metrics);
                             })
      .def(
          "series",
          [](py::object self) {
            const auto& h = self.cast<const SimulationHolder&>();
            py::dict out;
            const Eigen::Index n = h.run.result.t.size();
            for (const SeriesInfo& s : trajectory_series()) {
              const bool matrix = s.columns[0] != '\0';
              const Eigen::Index cols = s.cols(h.run.result);
              out[s.name] = n == 0 ? (matrix ? py::array_t<double>(std::vector<py::ssize_t>{0, 0})
                                             : py::array_t<double>(std::vector<py::ssize_t>{0}))
                                   : view(s.data(h.run.result), n, cols, matrix, self);
            }
            return out;
          },
          "every trajectory series as a read-only NumPy view of the C++ result (zero copy)")
      .def(
          "write",
          [](const SimulationHolder& h, const std::string& path) {
            py::gil_scoped_release release;
            write_replay(path, h.run); // a replay of a campaign point: with the CLI's replay attributes
          },
          py::arg("path"));
  m.def("simulate", &run_simulation, py::arg("study"), py::arg("perturbation") = py::none(),
        py::arg("sample") = py::none(), py::arg("samples") = 0, py::arg("seed") = py::none());
  m.def("load_simulation", &load_simulation, py::arg("path"));
  m.def("is_campaign_file", [](const std::string& path) {
    const H5File f = H5File::open(path);
    return f.root().has_attribute("samples");
  });

  // Campaign.
  py::class_<CampaignHolder, std::shared_ptr<CampaignHolder>>(m, "CampaignHolder")
      .def_property_readonly("path", [](const CampaignHolder& h) { return h.data.path; })
      .def_property_readonly("samples", [](const CampaignHolder& h) { return h.data.n; })
      .def_property_readonly("seed", [](const CampaignHolder& h) { return h.data.id.seed; })
      .def_property_readonly("design", [](const CampaignHolder& h) { return h.data.id.design; })
      .def_property_readonly("study_hash", [](const CampaignHolder& h) { return h.data.id.study_hash; })
      .def_property_readonly("study",
                             [](const CampaignHolder& h) {
                               // The stored text, whole (CampaignData keeps the campaign part).
                               StudyConfig s = parse_study(h.data.study_text, h.data.study_path);
                               s.source_path = h.data.study_path;
                               return s;
                             })
      .def_property_readonly("done", [](const CampaignHolder& h) { return h.data.counts.done; })
      .def_property_readonly("computed", [](const CampaignHolder& h) { return h.computed; })
      .def_property_readonly("wall_time", [](const CampaignHolder& h) { return h.wall_time; })
      .def_property_readonly("has_worst_case",
                             [](const CampaignHolder& h) { return h.data.worst_case.has_value(); })
      .def(
          "replay",
          [](const CampaignHolder& h, std::optional<long> sample, const std::string& worst) {
            return replay_campaign_point(h.data, sample.value_or(-1), worst);
          },
          py::arg("sample") = py::none(), py::arg("worst") = "")
      .def(
          "requirement_results",
          [](const CampaignHolder& h) {
            // The study's requirements on every sample, by the evaluator `campaign` stores as
            // /requirements (requirements/requirements.hpp): the same table, from memory too.
            RequirementResults r;
            {
              py::gil_scoped_release release;
              r = evaluate_requirements(h.data);
            }
            std::vector<std::string> names, conditions;
            for (const Requirement& q : r.list) {
              names.push_back(q.name);
              conditions.push_back(q.condition);
            }
            const auto n = static_cast<py::ssize_t>(r.samples), m = static_cast<py::ssize_t>(r.list.size());
            py::array_t<std::int64_t> pass(std::vector<py::ssize_t>{n, m}), all(n);
            if (!r.pass.empty()) std::copy(r.pass.begin(), r.pass.end(), pass.mutable_data());
            if (!r.all.empty()) std::copy(r.all.begin(), r.all.end(), all.mutable_data());
            py::dict out;
            out["names"] = names;
            out["conditions"] = conditions;
            out["pass"] = pass;
            out["all"] = all;
            return out;
          },
          "per sample and requirement: 1 met, 0 not, -1 pending (empty without [requirements])")
      .def_property_readonly("factor_names",
                             [](const CampaignHolder& h) {
                               std::vector<std::string> out;
                               for (int id : h.data.factor_ids)
                                 out.emplace_back(kFactorInfo[static_cast<size_t>(id)].name);
                               return out;
                             })
      .def("arrays", &campaign_arrays)
      .def(
          "save",
          [](const CampaignHolder& h, const std::string& path, bool overwrite) {
            py::gil_scoped_release release;
            save_campaign(h, path, overwrite);
          },
          py::arg("path"), py::arg("overwrite") = false)
      .def(
          "report",
          [](const CampaignHolder& h, double level, double delta, bool search) {
            ReportOptions options;
            options.level = level;
            options.delta = delta;
            options.search = search;
            RobustnessReport r;
            {
              py::gil_scoped_release release;
              r = analyze(h.data, options);
            }
            return py::make_tuple(report_json(r).dump(), report_markdown(r));
          },
          py::arg("level") = 0.95, py::arg("delta") = 0.01, py::arg("search") = true);
  m.def(
      "campaign",
      [](const StudyConfig& study, long samples, int threads, std::optional<unsigned long long> seed,
         const std::string& out, bool progress, bool force, bool resume, bool search) {
        CampaignOptions o;
        o.samples = samples;
        o.threads = threads;
        o.seed_given = seed.has_value();
        o.seed = seed.value_or(0);
        o.out = out;
        o.progress = progress;
        o.force = force;
        o.resume = resume;
        if (o.resume && o.force) throw py::value_error("campaign: resume and force exclude each other");
        return out.empty() ? campaign_in_memory(study, o) : campaign_to_file(study, o, search);
      },
      py::arg("study"), py::arg("samples") = 0, py::arg("threads") = 0, py::arg("seed") = py::none(),
      py::arg("out") = "", py::arg("progress") = true, py::arg("force") = false, py::arg("resume") = false,
      py::arg("search") = true);
  m.def(
      "load_campaign",
      [](const std::string& path) {
        auto h = std::make_shared<CampaignHolder>();
        h->data = load_campaign(path);
        return h;
      },
      py::arg("path"));
  m.def(
      "compare",
      [](const std::string& a, const std::string& b, double alpha, int bootstrap, std::uint64_t seed) {
        CompareOptions o;
        o.alpha = alpha;
        o.bootstrap = bootstrap;
        o.seed = seed;
        nlohmann::ordered_json j;
        {
          py::gil_scoped_release release;
          j = compare_campaigns(a, b, o);
        }
        return py::make_tuple(j.dump(), compare_markdown(j));
      },
      py::arg("baseline"), py::arg("candidate"), py::arg("alpha") = 0.01, py::arg("bootstrap") = 2000,
      py::arg("seed") = 1);

  // Margins (app/margins.hpp: the command's own call).
  m.def(
      "margin",
      [](const StudyConfig& study, long samples, int evaluations, std::optional<unsigned long long> seed,
         int threads, const std::string& only, bool progress) {
        MarginRequest request;
        request.samples = samples;
        request.evaluations = evaluations;
        if (seed) request.seed = *seed;
        request.threads = threads;
        request.only = only;
        request.progress = progress;
        Margins result;
        stoppable_search([&] { result = margins(study, request); }, "margin interrupted (nothing kept)");
        return py::make_tuple(result.json, result.markdown, result.fails_own_study);
      },
      py::arg("study"), py::arg("samples") = 0, py::arg("evaluations") = -1, py::arg("seed") = py::none(),
      py::arg("threads") = 0, py::arg("only") = "", py::arg("progress") = true);

  // Robust synthesis (app/synthesis_pipeline.hpp: the command's own call).
  m.def(
      "synthesize",
      [](const StudyConfig& study, const std::string& out, const std::string& write_study, bool resume,
         bool force, int threads, bool progress) {
        SynthesisRequest request;
        request.out = out;
        request.write_study = write_study;
        request.resume = resume;
        request.force = force;
        request.threads = threads;
        request.progress = progress;
        Synthesis s;
        stoppable_search([&] { s = synthesize_study(study, request); },
                         "synthesis interrupted (the file keeps every complete iteration)");
        const synthesis::SynthesisResult& r = s.result;
        py::dict d;
        d["certified"] = r.certified;
        py::list names, gains;
        for (size_t k = 0; k < r.variables.size(); ++k) {
          names.append(r.variables[k].name);
          gains.append(r.variables[k].base * std::exp(r.y[k]));
        }
        d["variables"] = names;
        d["values"] = gains;
        d["y"] = r.y;
        d["requirements"] = [&] {
          py::list l;
          for (const Requirement& q : r.requirements)
            l.append(q.name);
          return l;
        }();
        py::list iterations;
        for (const synthesis::Iteration& it : r.oa.iterations) {
          py::dict i;
          i["scenarios"] = it.scenarios;
          i["inner_evaluations"] = it.inner_evaluations;
          i["objective"] = it.objective;
          i["max_constraint"] = it.max_constraint;
          i["adversary_worst"] = it.adversary.worst;
          i["added"] = it.adversary.added;
          i["found_by"] = it.adversary.found_by;
          iterations.append(i);
        }
        d["iterations"] = iterations;
        d["scenarios"] = static_cast<long>(r.scenarios.size());
        d["simulations"] = r.simulations;
        d["infeasibility"] =
            r.certified ? py::object(py::none()) : py::object(py::str(r.infeasibility.statement));
        const synthesis::Verification& v = r.verification;
        py::dict ver;
        ver["samples"] = v.samples;
        ver["all_met"] = v.all_met;
        ver["met"] = v.met;
        if (v.has_target) {
          ver["yield"] = v.yield.estimate;
          ver["yield_lo"] = v.yield.lo;
          ver["yield_hi"] = v.yield.hi;
          ver["verdict"] = std::string(to_string(v.yield.verdict));
        }
        if (v.has_margins) {
          ver["k_det_parameters"] = v.k_parameters;
          ver["k_det_initial_state"] = v.k_initial;
          if (std::isfinite(v.k_control_period)) ver["k_det_control_period"] = v.k_control_period;
          if (std::isfinite(v.k_delay)) ver["k_det_delay"] = v.k_delay;
        }
        d["verification"] = ver;
        if (s.has_front) {
          // The box-scale front (synthesis/box_scale_front.hpp): one synthesis per scale k.
          py::dict fr;
          py::list points;
          for (size_t i = 0; i < s.front.points.size(); ++i) {
            const synthesis::FrontPoint& p = s.front.points[i];
            py::dict x;
            x["k"] = p.k;
            x["bisection"] = p.bisection;
            x["certified"] = p.certified;
            x["objective"] = p.objective;
            x["y"] = p.y;
            x["iterations"] = p.iterations;
            x["simulations"] = p.simulations;
            x["pareto"] = i < s.front.pareto.size() && s.front.pareto[i] != 0;
            points.append(x);
          }
          fr["points"] = points;
          fr["chosen"] = s.front.chosen;
          fr["k_certified"] = std::isfinite(s.front.k_certified) ? py::object(py::float_(s.front.k_certified))
                                                                 : py::object(py::none());
          fr["k_failed"] = std::isfinite(s.front.k_failed) ? py::object(py::float_(s.front.k_failed))
                                                           : py::object(py::none());
          d["front"] = fr;
        } else {
          d["front"] = py::none();
        }
        if (s.has_structures) {
          // The structural choices (synthesis/structure_choices.hpp): one synthesis per structure.
          py::list runs;
          for (const synthesis::StructureRun& x : s.structures.runs) {
            py::dict e;
            e["distribution"] = std::string(to_string(x.structure.distribution));
            e["integral_start"] = std::string(to_string(x.structure.integral_start));
            e["certified"] = x.certified;
            e["objective"] = x.objective;
            e["y"] = x.y;
            e["iterations"] = x.iterations;
            e["simulations"] = x.simulations;
            e["violated"] = x.violated;
            e["violation"] = x.violation;
            runs.append(e);
          }
          py::dict st;
          st["runs"] = runs;
          st["chosen"] = s.structures.chosen;
          d["structures"] = st;
        } else {
          d["structures"] = py::none();
        }
        d["summary"] = s.summary;
        // The study --write-study writes, read back: Python's study is the CLI's file.
        const std::string text = synthesized_study_text(study, r, out, s.has_front ? &s.front : nullptr);
        StudyConfig written = parse_study(text, "<synthesize>");
        written.source_text = text;
        d["study"] = written;
        return d;
      },
      py::arg("study"), py::arg("out") = "", py::arg("write_study") = "", py::arg("resume") = false,
      py::arg("force") = false, py::arg("threads") = 0, py::arg("progress") = true);

  // Design and tune.
  m.def(
      "design",
      [](const StudyConfig& study, int threads) {
        GainDesignResult r;
        {
          py::gil_scoped_release release;
          r = design_gains(study, study.design, threads);
        }
        py::dict out = design_dict(r);
        out["study"] = with_controller(study, r.controller, "designed by bipedmc.design (Python)");
        return out;
      },
      py::arg("study"), py::arg("threads") = 0);
  m.def(
      "tune",
      [](const StudyConfig& study, int threads, long gain_sets, long samples, bool progress) {
        TuneOptions o;
        o.threads = threads;
        o.gain_sets = gain_sets;
        o.samples = samples;
        o.progress = progress;
        validate_tune(study, study.tune, o);
        TuneSweep sweep = plan_sweep(study, study.tune, o);
        const auto start = std::chrono::steady_clock::now();
        const int t = thread_count(threads, study.campaign.threads);
        const int signal = stoppable([&] {
          Progress bar(sweep.pending(), progress, stderr, "simulations");
          sweep.computed = evaluate_sweep(study, sweep, t,
                                          [&](long finished, long failed) { bar.update(finished, failed); });
          sweep.failed = 0;
          for (const TuneRow& row : sweep.rows)
            sweep.failed += row.status > 0;
          bar.finish(sweep.computed, sweep.failed);
          return g_stop_signal.load();
        });
        raise_if_stopped(signal, "tune interrupted (nothing kept)");
        sweep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        sweep.threads = t;
        finish_sweep(sweep);
        py::dict out = tune_dict(sweep);
        if (sweep.recommendation.index >= 0)
          out["study"] =
              with_controller(study, sweep.controllers[static_cast<size_t>(sweep.recommendation.index)],
                              "recommended by bipedmc.tune (Python)");
        else
          out["study"] = py::none();
        return out;
      },
      py::arg("study"), py::arg("threads") = 0, py::arg("gain_sets") = 0, py::arg("samples") = 0,
      py::arg("progress") = true);
}
