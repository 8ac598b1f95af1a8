#include "tune/tune_file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "exec/atomic_file.hpp"
#include "exec/build_info.hpp"
#include "io/build_attributes.hpp"
#include "io/damage_note.hpp"
#include "io/hdf5_attribute_archive.hpp"
#include "io/hdf5_file.hpp"
#include "io/simulation_writer.hpp"
#include "model/biped_params.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One per-pair metric of the file: G x M (cols 1) or G x M x cols.
struct PairMetric {
  const char* name;
  int cols;
  const char* units;
  const char* column_set; ///< "coords", "actuators" or ""
  const char* description;
  double (*get)(const TuneRow&, int col);
  void (*set)(TuneRow&, int col, double value);
};

#define BIPEDMC_VEC_FIELD(field)                                                                             \
  [](const TuneRow& r, int c) { return r.field[c]; }, [](TuneRow& r, int c, double v) { r.field[c] = v; }
#define BIPEDMC_SCALAR_FIELD(field)                                                                          \
  [](const TuneRow& r, int) { return r.field; }, [](TuneRow& r, int, double v) { r.field = v; }

const PairMetric kPairMetrics[] = {
    {"max_abs_e", kNumCoords, "m, m, rad", "coords", "max over the DSP of |e_i| = |p_i - p_d,i|",
     BIPEDMC_VEC_FIELD(max_abs_e)},
    {"mu_required", 1, "1", "", "max over the DSP and both feet of |F_x| / F_y (+inf: contact lost)",
     BIPEDMC_SCALAR_FIELD(mu_required)},
    {"peak_tau", kNumActuators, "N m", "actuators", "max over the DSP of |tau_j|",
     BIPEDMC_VEC_FIELD(peak_tau)},
    {"torque_tv", kNumActuators, "N m", "actuators",
     "total variation of tau_j on the output grid (chattering)", BIPEDMC_VEC_FIELD(torque_tv)},
    {"nu_realized", kNumCoords, "1", "coords", "max over the DSP of the realized nu_i of (20)",
     BIPEDMC_VEC_FIELD(nu_realized)},
    {"nu_design", kNumCoords, "1", "coords", "nu_i of (20) of the design (max over the reference)",
     BIPEDMC_VEC_FIELD(nu_design)},
    {"alpha", kNumCoords, "s/m, s/m, s/rad", "coords",
     "alpha the controller used ((21) when alpha_from_epsilon)", BIPEDMC_VEC_FIELD(alpha)},
    {"alpha_margin", kNumCoords, "1", "coords", "alpha_i / alpha_i,required (>= 1: (21) holds on this run)",
     BIPEDMC_VEC_FIELD(alpha_margin)},
};

#undef BIPEDMC_VEC_FIELD
#undef BIPEDMC_SCALAR_FIELD

void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
}

/// A G x M (x k) dataset, chunked one gain set per chunk, shuffled and deflated.
template <class T>
H5Dataset write_pair_dataset(H5Group& group, const std::string& name, const std::vector<T>& data, hsize_t g,
                             hsize_t m, hsize_t k) {
  const bool is_double = std::is_same_v<T, double>;
  std::vector<hsize_t> dims{g, m};
  if (k > 1) dims.push_back(k);
  std::vector<hsize_t> chunk = dims;
  chunk[0] = 1;
  const std::string where = group.where() + "/" + name;
  const H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (dcpl.valid())
    check(H5Pset_obj_track_times(dcpl.get(), 0), "untrack the times of " + where); // same bytes
  const H5Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!space.valid() || !dcpl.valid() || !lcpl.valid())
    throw std::runtime_error("HDF5: cannot prepare " + where);
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), "create the groups of " + where);
  if (g > 0 && m > 0) {
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "chunk " + where);
    check(H5Pset_shuffle(dcpl.get()), "shuffle " + where);
    check(H5Pset_deflate(dcpl.get(), 4), "deflate " + where);
  }
  const H5Id set(H5Dcreate2(group.id(), name.c_str(), is_double ? H5T_IEEE_F64LE : H5T_STD_I64LE, space.get(),
                            lcpl.get(), dcpl.get(), H5P_DEFAULT),
                 H5Dclose);
  if (!set.valid()) throw std::runtime_error("HDF5: cannot create dataset " + where);
  if (!data.empty())
    check(H5Dwrite(set.get(), is_double ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                   data.data()),
          "write dataset " + where);
  return group.open_dataset(name);
}

void annotate(H5Dataset& d, const std::string& units, const std::string& description,
              const std::vector<std::string>& columns = {}) {
  d.write_string_attribute("units", units);
  d.write_string_attribute("description", description);
  if (!columns.empty()) d.write_strings_attribute("columns", columns);
}

void annotate(H5Dataset&& d, const std::string& units, const std::string& description,
              const std::vector<std::string>& columns = {}) {
  annotate(d, units, description, columns);
}

std::vector<std::string> status_names() {
  std::vector<std::string> names;
  for (int c = 0; c < kNumSimStatus; ++c)
    names.emplace_back(to_string(static_cast<SimStatus>(c)));
  return names;
}

void write_range(H5Group& g, const char* name, const ScaleRange& r) {
  g.write_doubles_attribute(name, {r.lo, r.hi});
}

void write_tune_group(H5Group& root, const CampaignStudy& study, const TuneConfig& tune,
                      const TuneSweep& sweep) {
  const TuneConfig& t = tune;
  H5Group g = root.create_group("tune");
  g.write_string_attribute("design", to_string(t.design));
  g.write_int_attribute("gain_sets", t.gain_sets);
  g.write_int_attribute("grid_points", t.grid_points);
  g.write_string_attribute("spacing", t.log_spacing ? "log" : "linear");
  g.write_int_attribute("include_base", t.include_base ? 1 : 0);
  write_range(g, "lambda_scale", t.lambda_scale);
  write_range(g, "sigma_scale", t.sigma_scale);
  write_range(g, "eta_scale", t.eta_scale);
  write_range(g, "epsilon_scale", t.epsilon_scale);
  write_range(g, "alpha_scale", t.alpha_scale);
  g.write_string_attribute("seed", std::to_string(t.seed));
  g.write_int_attribute("samples", t.samples);
  g.write_doubles_attribute("tracking_scale",
                            {t.tracking_scale[0], t.tracking_scale[1], t.tracking_scale[2]});
  g.write_double_attribute("mu_max", sweep.constraints.mu_max); // resolved: campaign.mu_limit when 0
  g.write_double_attribute("tau_max", sweep.constraints.tau_max);
  g.write_int_attribute("max_failures", sweep.constraints.max_failures);
  g.write_int_attribute("require_lyapunov", sweep.constraints.require_lyapunov ? 1 : 0);
  g.write_double_attribute("nu_design_max", sweep.constraints.nu_design_max);
  g.write_string_attribute("objective", t.objective);
  g.write_strings_attribute("pareto", t.pareto);
  g.write_string_attribute("sample_design", to_string(study.campaign.design));
  g.write_string_attribute("sample_seed", std::to_string(study.campaign.seed));
}

void write_uncertainty_group(H5Group& root, const UncertaintyConfig& u) {
  H5Group g = root.create_group("uncertainty");
  write_setting_attributes(g, u); // mode, side; the bounds are datasets
  g.write_dataset("m", u.bound.m.data(), 5);
  g.write_dataset("I", u.bound.I.data(), 5);
  g.write_dataset("l", u.bound.l.data(), 5);
  g.write_dataset("d", u.bound.d.data(), 5);
  g.write_dataset("p_error", u.p_error_bound.data(), 3);
  g.write_dataset("p_dot_error", u.p_dot_error_bound.data(), 3);
}

template <int N>
void write_gain_vectors(H5Group& g, const char* name, const std::vector<ControllerConfig>& c,
                        Eigen::Matrix<double, N, 1> ControllerConfig::*field, const char* units,
                        const char* description, const std::vector<std::string>& columns, bool nan = false) {
  std::vector<double> v;
  for (const ControllerConfig& k : c)
    for (int i = 0; i < N; ++i)
      v.push_back(nan ? kNaN : (k.*field)[i]);
  annotate(g.write_dataset(name, v.data(), c.size(), N), units, description, columns);
}

void write_gain_sets(H5Group& root, const CampaignStudy& study, const TuneSweep& s) {
  H5Group g = root.create_group("gain_sets");
  const auto n = static_cast<hsize_t>(s.size());
  std::vector<double> scale, unit;
  std::vector<std::int64_t> base;
  for (const GainSet& set : s.gain_sets) {
    scale.insert(scale.end(), set.scale.begin(), set.scale.end());
    unit.insert(unit.end(), set.unit.begin(), set.unit.end());
    base.push_back(set.base ? 1 : 0);
  }
  const std::vector<std::string> factors(kGainFactorNames.begin(), kGainFactorNames.end());
  annotate(g.write_dataset("scale", scale.data(), n, kNumGainFactors), "1",
           "scale factors on the base [controller] vectors", factors);
  annotate(g.write_dataset("unit", unit.data(), n, kNumGainFactors), "1",
           "design coordinate in [0, 1] of every varied factor (NaN: fixed or base)", factors);
  annotate(g.write_dataset("base", base.data(), n), "1", "1: the study's own gains (every factor 1)");
  const std::vector<std::string> coords(kCoordNames.begin(), kCoordNames.end());
  write_gain_vectors<3>(g, "Lambda", s.controllers, &ControllerConfig::Lambda, "1/s", "diagonal of Lambda",
                        coords);
  write_gain_vectors<3>(g, "sigma", s.controllers, &ControllerConfig::sigma, "m/s^2, m/s^2, rad/s^2",
                        "robustness margin sigma", coords);
  write_gain_vectors<5>(g, "eta", s.controllers, &ControllerConfig::eta, "N m", "torque-space bound eta",
                        {kLinkNames.begin(), kLinkNames.end()});
  write_gain_vectors<3>(g, "epsilon", s.controllers, &ControllerConfig::epsilon, "m/s, m/s, rad/s",
                        "boundary-layer widths epsilon", coords);
  const bool from_eps = study.controller.alpha_from_epsilon;
  write_gain_vectors<3>(g, "alpha", s.controllers, &ControllerConfig::alpha, "s/m, s/m, s/rad",
                        from_eps ? "NaN: alpha from (21) per sample (controller.alpha_from_epsilon), see "
                                   "/metrics/alpha"
                                 : "tanh slopes alpha",
                        coords, from_eps);
}

void write_samples(H5Group& root, const TuneSweep& s) {
  std::vector<double> v;
  for (const auto& p : s.perturbations)
    v.insert(v.end(), p.begin(), p.end());
  annotate(root.write_dataset("samples", v.data(), static_cast<hsize_t>(s.samples), kNumSampled),
           "1 (m1..d5), m, m, rad, m/s, m/s, rad/s",
           "common random numbers: sample j of the campaign sampler, run by every gain set",
           {kSampledNames.begin(), kSampledNames.end()});
}

void write_metrics(H5Group& root, const TuneSweep& s) {
  H5Group g = root.create_group("metrics");
  const auto gn = static_cast<hsize_t>(s.size()), m = static_cast<hsize_t>(s.samples);
  std::vector<std::int64_t> status;
  std::vector<double> e;
  for (const TuneRow& r : s.rows) {
    status.push_back(r.status);
    e.push_back(r.status < 0 ? kNaN : tracking_error(r, s.tracking_scale));
  }
  std::vector<std::int64_t> met;
  for (const TuneRow& r : s.rows)
    met.push_back(r.requirements_met);
  H5Dataset rq = write_pair_dataset(g, "requirements_met", met, gn, m, 1);
  rq.write_string_attribute("description", "(gain set, sample): 1 every [requirements] entry met, 0 not, "
                                           "-1 the study states none or the pair is pending");
  H5Dataset st = write_pair_dataset(g, "status", status, gn, m, 1);
  st.write_strings_attribute("codes", status_names());
  st.write_string_attribute("description", "(gain set, sample): -1 pending, else an index into `codes`");
  annotate(write_pair_dataset(g, "tracking_error", e, gn, m, 1), "1",
           "max_i max_t |e_i| / tracking_scale_i (+inf: the run did not complete the DSP)");
  for (const PairMetric& pm : kPairMetrics) {
    std::vector<double> v;
    v.reserve(s.rows.size() * static_cast<size_t>(pm.cols));
    for (const TuneRow& r : s.rows)
      for (int c = 0; c < pm.cols; ++c)
        v.push_back(r.status < 0 ? kNaN : pm.get(r, c));
    annotate(write_pair_dataset(g, pm.name, v, gn, m, static_cast<hsize_t>(pm.cols)), pm.units,
             pm.description, column_names(pm.column_set));
  }
}

void write_objectives(H5Group& root, const TuneSweep& s) {
  H5Group g = root.create_group("objectives");
  const auto n = static_cast<hsize_t>(s.size());
  static const char* const kDescriptions[kNumTuneObjectives] = {
      "max over the samples of the tracking error (+inf when a sample failed)",
      "99 % quantile (order statistic ceil(0.99 M)) of the tracking error",
      "max over the samples of the required friction coefficient",
      "max over the samples and actuators of peak |tau_j|",
      "max over the samples of the summed torque total variation (chattering)",
      "max over the samples and coordinates of the realized nu_i of (20) (< 1: (20) held)",
      "max over the samples and coordinates of the design nu_i of (20) (+inf: design infeasible)",
      "samples with design_infeasible or some realized nu_i >= 1",
      "samples whose status is not ok"};
  for (int k = 0; k < kNumTuneObjectives; ++k) {
    std::vector<double> v;
    for (const TuneObjectives& o : s.objectives)
      v.push_back(o[static_cast<size_t>(k)]);
    annotate(g.write_dataset(kTuneObjectiveNames[static_cast<size_t>(k)], v.data(), n),
             kTuneObjectiveUnits[static_cast<size_t>(k)], kDescriptions[k]);
  }
  std::vector<std::int64_t> met, flag;
  std::vector<double> violation;
  for (long i = 0; i < s.size(); ++i) {
    const ConstraintCheck c = check_constraints(
        s.objectives[static_cast<size_t>(i)], s.constraints, s.samples,
        s.requirement_failures.empty() ? 0 : s.requirement_failures[static_cast<size_t>(i)]);
    met.push_back(c.all() ? 1 : 0);
    violation.push_back(c.violation);
    flag.push_back(s.pareto[static_cast<size_t>(i)] ? 1 : 0);
  }
  annotate(g.write_dataset("feasible", met.data(), n), "1", "1: the gain set meets every [tune] constraint");
  annotate(g.write_dataset("violation", violation.data(), n), "1",
           "sum of the relative constraint excesses (0: feasible)");
  annotate(g.write_dataset("pareto", flag.data(), n), "1", "1: in the Pareto set");
  std::vector<std::int64_t> idx;
  for (long i = 0; i < s.size(); ++i)
    if (s.pareto[static_cast<size_t>(i)]) idx.push_back(i);
  H5Dataset p = root.write_dataset("pareto", idx.data(), static_cast<hsize_t>(idx.size()));
  std::vector<std::string> names;
  for (int k : s.pareto_objectives)
    names.emplace_back(kTuneObjectiveNames[static_cast<size_t>(k)]);
  annotate(p, "1", "indices of the non-dominated gain sets (all objectives of `objectives` minimised)");
  p.write_strings_attribute("objectives", names);
}

void write_file(H5File& file, const CampaignStudy& study, const TuneConfig& tune, const TuneSweep& s) {
  H5Group root = file.root();
  write_provenance(root, "tune", study);
  root.write_string_attribute("study_hash", study_hash(study.source_text));
  root.write_int_attribute("gain_sets", s.size());
  root.write_int_attribute("samples", s.samples);
  root.write_string_attribute("mode", to_string(study.uncertainty.mode));
  root.write_int_attribute("complete", s.complete ? 1 : 0);
  root.write_int_attribute("recommended", s.complete ? s.recommendation.index : -1);
  root.write_int_attribute("closest", s.complete ? s.recommendation.closest : -1);
  root.write_string_attribute("recommendation", s.complete ? s.recommendation.reason : "sweep incomplete");
  root.write_int_attribute("threads", s.threads);
  root.write_double_attribute("wall_time", s.wall_time);
  root.write_double_attribute("L", study.robot.L);
  root.write_double_attribute("g", study.robot.g);
  write_configuration(root, study, study.controller, nullptr); // the base gains
  H5Group params = root.create_group("params");
  write_parameter_group(params, "nominal", study.robot, "nominal robot of the study");
  write_uncertainty_group(root, study.uncertainty);
  write_tune_group(root, study, tune, s);
  write_gain_sets(root, study, s);
  write_samples(root, s);
  write_metrics(root, s);
  if (s.complete) write_objectives(root, s);
}

} // namespace

void write_tune_file(const std::string& path, const CampaignStudy& study, const TuneConfig& tune,
                     const TuneSweep& sweep) {
  // run_tune refused an existing file without --force before the sweep ran; what is replaced
  // here is that file (--force) or the interrupted sweep being resumed.
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        H5File file = H5File::create(tmp, H5File::Create::kTruncate);
        write_file(file, study, tune, sweep);
        file.close();
      },
      true);
}

void read_tune_rows(const std::string& path, const CampaignStudy& study, TuneSweep& sweep) {
  if (!std::filesystem::exists(path)) throw CampaignRefused(path + " does not exist: nothing to resume");
  const H5File file = H5File::open(path);
  note_damage_unchecked(file);
  const H5Group root = file.root();
  if (!root.has_attribute("kind") || root.read_string_attribute("kind") != "tune")
    throw CampaignMismatch(path + " is not a bipedmc tune file");
  const std::string why =
      root.read_string_attribute("study_hash") != study_hash(study.source_text) ? "the study file differs"
      : root.read_int_attribute("gain_sets") != sweep.size()
          ? "the number of gain sets differs (" + std::to_string(root.read_int_attribute("gain_sets")) +
                " in the file, " + std::to_string(sweep.size()) + " now)"
      : root.read_int_attribute("samples") != sweep.samples
          ? "the number of samples differs (" + std::to_string(root.read_int_attribute("samples")) +
                " in the file, " + std::to_string(sweep.samples) + " now)"
          : "";
  if (!why.empty()) throw CampaignMismatch(path + " belongs to another tune sweep: " + why);
  const std::string isa = recorded_isa(root); // "generic" for a file written before it was recorded
  if (isa != kBuildIsa) throw CampaignMismatch(another_isa_reason(path, isa, kBuildIsa, "rows", "sweep"));
  const H5Array<double> scale = root.read_doubles("gain_sets/scale");
  // Every value read is checked before it is used (a damaged file, issue #31).
  if (scale.shape.size() != 2 || scale.rows() != static_cast<size_t>(sweep.size()) ||
      scale.cols() != static_cast<size_t>(kNumGainFactors))
    throw CampaignMismatch(path + ": /gain_sets/scale has the wrong shape (a damaged file?)");
  for (long g = 0; g < sweep.size(); ++g)
    for (int f = 0; f < kNumGainFactors; ++f)
      if (scale(static_cast<size_t>(g), static_cast<size_t>(f)) !=
          sweep.gain_sets[static_cast<size_t>(g)].scale[static_cast<size_t>(f)])
        throw CampaignMismatch(path + " belongs to another tune sweep: gain set " + std::to_string(g) +
                               " differs");
  const H5Array<std::int64_t> status = root.read_ints("metrics/status");
  if (status.values.size() != sweep.rows.size())
    throw CampaignMismatch(path + ": /metrics/status has the wrong shape");
  for (size_t k = 0; k < sweep.rows.size(); ++k) {
    if (status.values[k] < -1 || status.values[k] >= kNumSimStatus)
      throw CampaignMismatch(path + ": /metrics/status: code " + std::to_string(status.values[k]) +
                             " of row " + std::to_string(k) + " is neither -1 (pending) nor one of the " +
                             std::to_string(kNumSimStatus) + " codes (a damaged file?)");
    sweep.rows[k].status = status.values[k];
  }
  if (!root.contains("metrics/requirements_met")) {
    if (sweep.constraints.requirements)
      throw CampaignMismatch(path +
                             ": has no /metrics/requirements_met (written before tune read [requirements]): "
                             "run the sweep anew with --force");
  } else {
    const H5Array<std::int64_t> met = root.read_ints("metrics/requirements_met");
    if (met.values.size() != sweep.rows.size())
      throw CampaignMismatch(path + ": /metrics/requirements_met has the wrong shape");
    for (size_t k = 0; k < sweep.rows.size(); ++k) {
      if (met.values[k] < -1 || met.values[k] > 1)
        throw CampaignMismatch(path + ": /metrics/requirements_met holds a value that is not -1, 0 or 1");
      sweep.rows[k].requirements_met = met.values[k];
    }
  }
  for (const PairMetric& pm : kPairMetrics) {
    const H5Array<double> v = root.read_doubles(std::string("metrics/") + pm.name);
    if (v.values.size() != sweep.rows.size() * static_cast<size_t>(pm.cols))
      throw CampaignMismatch(path + ": /metrics/" + pm.name + " has the wrong shape");
    for (size_t k = 0; k < sweep.rows.size(); ++k)
      for (int c = 0; c < pm.cols; ++c)
        pm.set(sweep.rows[k], c, v.values[k * static_cast<size_t>(pm.cols) + static_cast<size_t>(c)]);
  }
  for (TuneRow& r : sweep.rows) // pending rows are recomputed from scratch
    if (r.status < 0) r = TuneRow{};
}

} // namespace bipedmc
