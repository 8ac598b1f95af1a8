#include "campaign/campaign_file.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "campaign/campaign_size.hpp"
#include "exec/atomic_file.hpp"
#include "exec/build_info.hpp"
#include "exec/stop_signal.hpp"
#include "io/build_attributes.hpp"
#include "io/damage_note.hpp"
#include "io/hdf5_attribute_archive.hpp"
#include "io/simulation_writer.hpp"

namespace bipedmc {

namespace {

constexpr char kPerturbation[] = "samples/perturbation";
constexpr char kInitialError[] = "samples/initial_error";
constexpr char kFactors[] = "samples/implementation_factors";
constexpr char kStatus[] = "samples/status";
constexpr char kMessage[] = "samples/message";
constexpr char kWorstCase[] = "worst_case";

/// A stored status code as a SimStatus; a code outside the table is a damaged file.
SimStatus status_of_code(std::int64_t code, const std::string& where) {
  if (code < 0 || code >= kNumSimStatus)
    throw std::runtime_error(where + ": status code " + std::to_string(code) + " is not one of the " +
                             std::to_string(kNumSimStatus) + " codes");
  return static_cast<SimStatus>(code);
}

std::vector<std::string> status_names() {
  std::vector<std::string> names;
  for (int c = 0; c < kNumSimStatus; ++c)
    names.emplace_back(to_string(static_cast<SimStatus>(c)));
  return names;
}

/// The class of each code (failure_class: ok, design, closed_loop), so that a reader of the
/// file applies the failure rules without a table of its own (src/campaign/README.md, "Failures").
std::vector<std::string> status_classes() {
  std::vector<std::string> classes;
  for (int c = 0; c < kNumSimStatus; ++c)
    classes.emplace_back(failure_class(static_cast<SimStatus>(c)));
  return classes;
}

void write_vec(H5Group& g, const char* name, const double* data, hsize_t n) {
  g.write_dataset(name, data, n);
}

void write_study_groups(H5Group& root, const CampaignStudy& study) {
  H5Group unc = root.create_group("uncertainty");
  write_setting_attributes(unc, study.uncertainty); // mode, side; the bounds are datasets
  const RelativeErrors& b = study.uncertainty.bound;
  write_vec(unc, "m", b.m.data(), 5);
  write_vec(unc, "I", b.I.data(), 5);
  write_vec(unc, "l", b.l.data(), 5);
  write_vec(unc, "d", b.d.data(), 5);
  write_vec(unc, "p_error", study.uncertainty.p_error_bound.data(), 3);
  write_vec(unc, "p_dot_error", study.uncertainty.p_dot_error_bound.data(), 3);
  // The distribution inside the box (src/uq/README.md): distribution_<g> are attributes; the
  // parameters a distribution uses are datasets, the others not written (the default file
  // has the datasets it had before distributions existed).
  const UncertaintyConfig& u = study.uncertainty;
  static const char* const kGroups[4] = {"m", "I", "l", "d"};
  for (int g = 0; g < 4; ++g) {
    const GroupDistribution& dist = u.group_distribution(g);
    if (dist.kind == uq::MarginalKind::kTruncatedNormal)
      write_vec(unc, ("sd_" + std::string(kGroups[g])).c_str(), dist.sd.data(), 5);
    if (dist.kind == uq::MarginalKind::kTriangular)
      write_vec(unc, ("mode_" + std::string(kGroups[g])).c_str(), dist.mode.data(), 5);
  }
  if (!u.correlation_m_I.isZero(0.0)) write_vec(unc, "correlation_m_I", u.correlation_m_I.data(), 5);

  // alpha as the study gives it; per sample, the alpha actually used is /metrics/alpha.
  write_configuration(root, study, study.controller, nullptr);
  H5Group params = root.create_group("params");
  write_parameter_group(params, "nominal", study.robot, "nominal robot of the study");

  H5Group camp = root.create_group("campaign");
  const CampaignConfig& k = study.campaign;
  camp.write_int_attribute("block", k.block);
  camp.write_double_attribute("mu_limit", k.mu_limit);
  camp.write_double_attribute("target_epsilon", k.target_epsilon);
  camp.write_double_attribute("target_delta", k.target_delta);
  camp.write_int_attribute("worst_case_starts", k.worst_case_starts);
  camp.write_int_attribute("worst_case_evaluations", k.worst_case_evaluations);
}

void check_identity(const CampaignIdentity& have, const CampaignIdentity& want, const std::string& path) {
  std::ostringstream why;
  if (have.study_hash != want.study_hash)
    why << "the study file differs (hash " << have.study_hash << " in the file, " << want.study_hash
        << " now)";
  else if (have.seed != want.seed)
    why << "the seed differs (" << have.seed << " in the file, " << want.seed << " now)";
  else if (have.design != want.design)
    why << "the design differs (" << have.design << " in the file, " << want.design << " now)";
  else if (have.samples != want.samples)
    why << "the number of samples differs (" << have.samples << " in the file, " << want.samples << " now)";
  else if (have.isa != want.isa) // the same campaign, computed by a build of another instruction set
    throw CampaignMismatch(another_isa_reason(path, have.isa, want.isa, "samples", "campaign"));
  else
    return;
  throw CampaignMismatch(path + " belongs to another campaign: " + why.str());
}

} // namespace

std::string study_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  std::ostringstream out;
  out << std::hex << std::setw(16) << std::setfill('0') << h;
  return out.str();
}

std::string metric_layout() {
  std::string names;
  for (const MetricInfo& m : kMetrics)
    names += (names.empty() ? "" : ",") + std::string(m.name) +
             (m.cols > 1 ? "[" + std::to_string(m.cols) + "]" : "");
  return names;
}

namespace {

/// Rows of a chunk of the per-sample datasets: the write block (the campaign writes block b as
/// rows [b * block, (b + 1) * block), so a block's write never rewrites another block's
/// chunk), or the smallest multiple of it of at least 64 rows for a small block (a chunk's
/// index entry and checksum cost about 20 bytes).
hsize_t chunk_rows(long block) {
  const long min_rows = 64;
  const long b = std::max(1L, block);
  return static_cast<hsize_t>(b * ((min_rows + b - 1) / b));
}

/// Writes a new campaign file's attributes, study groups and pre-allocated datasets, and every
/// sample's perturbation, into the open `file`.
void write_new_campaign(H5File& file, const CampaignStudy& study, const Sampler& sampler,
                        const CampaignIdentity& id, const std::string& shard, const std::string& path) {
  // A stop signal while a large file is allocated and filled ends the creation between two
  // datasets or two blocks of perturbations (the caller removes the partial file).
  const auto check_stop = [&path] {
    if (stop_requested()) throw CampaignCreationInterrupted(path, g_stop_signal.load());
  };
  const long n = id.samples;
  const hsize_t chunk = chunk_rows(study.campaign.block);
  H5Group root = file.root();
  // The instruction set of the build that computes (or, merged, computed) the samples: this
  // build's for a new campaign, the shards' for a merge (exec/build_info.hpp).
  write_provenance(root, "campaign", study, id.isa);
  root.write_string_attribute("metrics", metric_layout());
  root.write_string_attribute("study_hash", id.study_hash);
  root.write_string_attribute("seed", std::to_string(id.seed)); // 64-bit unsigned, exact as text
  root.write_string_attribute("design", id.design);
  root.write_int_attribute("samples", n);
  root.write_string_attribute("mode", to_string(study.uncertainty.mode));
  root.write_string_attribute("shard", shard);
  root.write_int_attribute("complete", 0);
  root.write_double_attribute("L", study.robot.L);
  root.write_double_attribute("g", study.robot.g);
  write_study_groups(root, study);

  const auto N = static_cast<hsize_t>(n);
  H5Dataset pert = root.create_fixed_dataset(kPerturbation, N, kNumSampledParams, 0.0, chunk);
  pert.write_strings_attribute("columns", {kSampledNames.begin(), kSampledNames.begin() + kNumSampledParams});
  pert.write_string_attribute("units", "1");
  pert.write_string_attribute("description",
                              "relative parameter errors E of every sample: phi -> (1 + E) phi");
  H5Dataset init = root.create_fixed_dataset(kInitialError, N, kNumSampled - kNumSampledParams, 0.0, chunk);
  init.write_strings_attribute("columns", {kSampledNames.begin() + kNumSampledParams, kSampledNames.end()});
  init.write_string_attribute("units", "m, m, rad, m/s, m/s, rad/s");
  init.write_string_attribute("description", "initial state error p(0) - p_d(0), p_dot(0) - p_dot_d(0)");
  // The varied implementation factors (none: no dataset, the file is as before factors existed).
  const std::vector<int>& varied = sampler.varied_factors();
  const auto nf = static_cast<hsize_t>(varied.size());
  std::optional<H5Dataset> factors;
  if (nf > 0) {
    const ImplementationUncertainty& fu = study.uncertainty.factors;
    std::vector<std::string> names, units, spacing;
    std::vector<double> lo, hi;
    for (int f : varied) {
      names.emplace_back(kFactorInfo[static_cast<size_t>(f)].name);
      units.emplace_back(kFactorInfo[static_cast<size_t>(f)].unit);
      spacing.emplace_back(fu.log_spaced(f) ? "log" : "linear");
      lo.push_back(fu.range[static_cast<size_t>(f)].lo);
      hi.push_back(fu.range[static_cast<size_t>(f)].hi);
    }
    factors.emplace(root.create_fixed_dataset(kFactors, N, nf, 0.0, chunk));
    factors->write_strings_attribute("columns", names);
    factors->write_strings_attribute("units", units);
    factors->write_strings_attribute("spacing", spacing);
    factors->write_doubles_attribute("lo", lo);
    factors->write_doubles_attribute("hi", hi);
    factors->write_string_attribute(
        "description", "implementation factors of every sample ([implementation_uncertainty]): the value "
                       "used in place of [implementation]'s; *_scale multiply its vector");
  }
  H5Dataset status = root.create_fixed_dataset(kStatus, N, 0, kStatusPending, chunk);
  status.write_strings_attribute("codes", status_names());
  status.write_strings_attribute("classes", status_classes());
  status.write_string_attribute("description", "-1 pending, otherwise index into the attribute codes");
  H5Dataset msg = root.create_fixed_strings(kMessage, N, kMessageWidth, chunk);
  msg.write_string_attribute("description", "reason of a failed sample (empty when ok)");
  for (const MetricInfo& m : kMetrics) {
    check_stop();
    H5Dataset d = root.create_fixed_dataset(std::string("metrics/") + m.name, N,
                                            m.cols == 1 ? 0 : static_cast<hsize_t>(m.cols),
                                            std::numeric_limits<double>::quiet_NaN(), chunk);
    d.write_string_attribute("units", m.units);
    d.write_string_attribute("description", m.description);
    if (m.cols > 1) d.write_strings_attribute("columns", column_names(m.column_set));
  }

  // Every sample's perturbation, block by block (memory flat in N).
  const long block = 4096;
  std::vector<double> p, e, fv;
  for (long first = 0; first < n; first += block) {
    check_stop();
    const long rows = std::min(block, n - first);
    p.assign(static_cast<size_t>(rows) * kNumSampledParams, 0.0);
    e.assign(static_cast<size_t>(rows) * (kNumSampled - kNumSampledParams), 0.0);
    fv.assign(static_cast<size_t>(rows) * nf, 0.0);
    for (long r = 0; r < rows; ++r) {
      const auto v = sampler.sample(first + r);
      std::copy(v.begin(), v.begin() + kNumSampledParams, p.begin() + r * kNumSampledParams);
      std::copy(v.begin() + kNumSampledParams, v.end(), e.begin() + r * (kNumSampled - kNumSampledParams));
      if (nf == 0) continue;
      const FactorValues f = sampler.factor_values(first + r);
      for (size_t j = 0; j < varied.size(); ++j)
        fv[static_cast<size_t>(r) * nf + j] = f[static_cast<size_t>(varied[j])];
    }
    if (factors) factors->write_rows(static_cast<hsize_t>(first), fv.data(), static_cast<hsize_t>(rows), nf);
    pert.write_rows(static_cast<hsize_t>(first), p.data(), static_cast<hsize_t>(rows), kNumSampledParams);
    init.write_rows(static_cast<hsize_t>(first), e.data(), static_cast<hsize_t>(rows),
                    kNumSampled - kNumSampledParams);
  }
}

} // namespace

CampaignFile CampaignFile::create(const std::string& path, const CampaignStudy& study, const Sampler& sampler,
                                  const CampaignIdentity& id, const std::string& shard, bool overwrite) {
  if (!overwrite && std::filesystem::exists(path)) {
    throw CampaignRefused(path + " exists: use --resume to complete it or --force to replace it");
  }
  // Before any file: refused (2) with the size and the free space.
  check_campaign_fits(path, id.samples, sampler.factor_dimensions());
  // Built under a temporary name and published once complete (write_file_atomically), so that
  // a crash while it is being created never leaves a half-made campaign file under `path`; the
  // handle stays open and the samples are then written in place, under `path`.
  std::optional<H5File> file;
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        try {
          file.emplace(H5File::create(tmp, H5File::Create::kTruncate));
          write_new_campaign(*file, study, sampler, id, shard, path);
          file->flush();
        } catch (const std::runtime_error& e) {
          file.reset(); // closed (or given up, on a full disk) before the partial file is removed
          if (dynamic_cast<const CampaignCreationInterrupted*>(&e) != nullptr ||
              dynamic_cast<const OutputError*>(&e) != nullptr ||
              dynamic_cast<const RefusalError*>(&e) != nullptr)
            throw;
          throw OutputError(path, e.what()); // an HDF5 failure, e.g. a full disk: exit 3
        }
      },
      overwrite);
  return CampaignFile(std::move(*file), path, id.samples);
}

CampaignFile CampaignFile::open_for_resume(const std::string& path, const CampaignIdentity& id,
                                           const std::string& shard) {
  if (!std::filesystem::exists(path)) throw CampaignRefused(path + " does not exist: nothing to resume");
  // A file that is not an HDF5 campaign is a refusal (2), not an output failure: nothing is
  // written to it.
  const auto refuse = [&path](const std::exception& e) {
    return CampaignMismatch(path + " is not a campaign file that can be resumed (" + e.what() + ")");
  };
  H5File opened = [&] {
    try {
      return H5File::open(path, H5File::Access::kReadWrite);
    } catch (const std::exception& e) {
      throw refuse(e);
    }
  }();
  CampaignFile f(std::move(opened), path, 0);
  note_damage_unchecked(f.file_);
  try {
    f.n_ = static_cast<long>(f.file_.root().read_int_attribute("samples"));
  } catch (const std::exception& e) {
    throw refuse(e);
  }
  check_identity(f.identity(), id, path);
  const H5Group root = f.file_.root();
  const std::string layout = root.has_attribute("metrics") ? root.read_string_attribute("metrics") : "";
  if (layout != metric_layout()) {
    throw CampaignMismatch(path + " was written by a bipedmc with another set of metrics (" +
                           (layout.empty() ? std::string("before the metric list was recorded") : layout) +
                           "); this version writes " + metric_layout() + ": run the campaign anew");
  }
  const std::string file_shard = root.read_string_attribute("shard");
  if (file_shard != shard) {
    auto describe = [](const std::string& s) {
      return s.empty() ? std::string("a whole campaign") : "shard " + s;
    };
    throw CampaignMismatch(
        path + " is " + describe(file_shard) + ", not " + describe(shard) + ": resume it " +
        (file_shard.empty() ? std::string("without --shard") : "with --shard " + file_shard));
  }
  return f;
}

CampaignFile CampaignFile::open_read(const std::string& path) {
  CampaignFile f(H5File::open(path, H5File::Access::kReadOnly), path, 0);
  note_damage_unchecked(f.file_);
  H5Group root = f.file_.root();
  if (!root.has_attribute("kind") || root.read_string_attribute("kind") != "campaign") {
    throw CampaignMismatch(path + " is not a bipedmc campaign file");
  }
  f.n_ = static_cast<long>(root.read_int_attribute("samples"));
  return f;
}

CampaignIdentity CampaignFile::identity() const {
  H5Group root = file_.root();
  CampaignIdentity id;
  id.study_hash = root.read_string_attribute("study_hash");
  id.seed = std::stoull(root.read_string_attribute("seed"));
  id.design = root.read_string_attribute("design");
  id.samples = static_cast<long>(root.read_int_attribute("samples"));
  id.isa = recorded_isa(root);
  return id;
}

std::vector<std::int64_t> CampaignFile::read_status(long first, long count) const {
  std::vector<std::int64_t> out(static_cast<size_t>(count));
  file_.root().open_dataset(kStatus).read_rows(static_cast<hsize_t>(first), out.data(),
                                               static_cast<hsize_t>(count), 1);
  // Every code is -1 (pending) or one of the kNumSimStatus codes, checked where it is read, so
  // that no reader (report, search, resume, merge) indexes with or skips a damaged value (a file
  // is untrusted input, issue #31).
  for (size_t k = 0; k < out.size(); ++k) {
    const std::int64_t c = out[k];
    if (c < kStatusPending || c >= kNumSimStatus)
      throw CampaignMismatch(path_ + ": /" + kStatus + ": code " + std::to_string(c) + " of sample " +
                             std::to_string(first + static_cast<long>(k)) +
                             " is neither -1 (pending) nor one of the " + std::to_string(kNumSimStatus) +
                             " codes (a damaged file?)");
  }
  return out;
}

std::vector<double> CampaignFile::read_metric(const MetricInfo& m, long first, long count) const {
  std::vector<double> out(static_cast<size_t>(count) * static_cast<size_t>(m.cols));
  file_.root()
      .open_dataset(std::string("metrics/") + m.name)
      .read_rows(static_cast<hsize_t>(first), out.data(), static_cast<hsize_t>(count),
                 static_cast<hsize_t>(m.cols));
  return out;
}

std::vector<double> CampaignFile::read_perturbations(long first, long count) const {
  std::vector<double> p(static_cast<size_t>(count) * kNumSampledParams);
  std::vector<double> e(static_cast<size_t>(count) * (kNumSampled - kNumSampledParams));
  H5Group root = file_.root();
  root.open_dataset(kPerturbation)
      .read_rows(static_cast<hsize_t>(first), p.data(), static_cast<hsize_t>(count), kNumSampledParams);
  root.open_dataset(kInitialError)
      .read_rows(static_cast<hsize_t>(first), e.data(), static_cast<hsize_t>(count),
                 kNumSampled - kNumSampledParams);
  std::vector<double> out(static_cast<size_t>(count) * kNumSampled);
  for (long r = 0; r < count; ++r) {
    std::copy(p.begin() + r * kNumSampledParams, p.begin() + (r + 1) * kNumSampledParams,
              out.begin() + r * kNumSampled);
    std::copy(e.begin() + r * (kNumSampled - kNumSampledParams),
              e.begin() + (r + 1) * (kNumSampled - kNumSampledParams),
              out.begin() + r * kNumSampled + kNumSampledParams);
  }
  return out;
}

std::vector<std::string> CampaignFile::factor_names() const {
  const H5Group root = file_.root();
  if (!root.contains(kFactors)) return {};
  return root.open_dataset(kFactors).read_strings_attribute("columns");
}

std::vector<double> CampaignFile::read_factors(long first, long count) const {
  const std::vector<std::string> names = factor_names();
  std::vector<double> out(static_cast<size_t>(count) * names.size());
  if (names.empty()) return out;
  file_.root().open_dataset(kFactors).read_rows(static_cast<hsize_t>(first), out.data(),
                                                static_cast<hsize_t>(count),
                                                static_cast<hsize_t>(names.size()));
  return out;
}

std::vector<std::string> CampaignFile::read_messages(long first, long count) const {
  return file_.root().open_dataset(kMessage).read_string_rows(static_cast<hsize_t>(first),
                                                              static_cast<hsize_t>(count));
}

void CampaignFile::write_samples(long first, const std::vector<SampleMetrics>& rows,
                                 const std::vector<std::string>& messages) {
  if (rows.empty()) return;
  H5Group root = file_.root();
  const auto f = static_cast<hsize_t>(first);
  const auto n = static_cast<hsize_t>(rows.size());
  std::vector<double> buf;
  for (const MetricInfo& m : kMetrics) {
    buf.resize(rows.size() * static_cast<size_t>(m.cols));
    for (size_t r = 0; r < rows.size(); ++r) {
      for (int c = 0; c < m.cols; ++c)
        buf[r * static_cast<size_t>(m.cols) + static_cast<size_t>(c)] =
            rows[r].values[static_cast<size_t>(m.offset + c)];
    }
    root.open_dataset(std::string("metrics/") + m.name)
        .write_rows(f, buf.data(), n, static_cast<hsize_t>(m.cols));
  }
  root.open_dataset(kMessage).write_string_rows(f, messages);
  file_.flush(); // metrics and messages are on disk before any status says "done"
  std::vector<std::int64_t> status(rows.size());
  for (size_t r = 0; r < rows.size(); ++r)
    status[r] = static_cast<std::int64_t>(rows[r].status);
  root.open_dataset(kStatus).write_rows(f, status.data(), n, 1);
  file_.flush();
}

void CampaignFile::write_sample_runs(long first, const std::vector<char>& done,
                                     const std::vector<SampleMetrics>& rows,
                                     const std::vector<std::string>& messages) {
  const long n = static_cast<long>(done.size());
  for (long k = 0; k < n;) {
    if (!done[static_cast<size_t>(k)]) {
      ++k;
      continue;
    }
    long j = k;
    while (j < n && done[static_cast<size_t>(j)])
      ++j;
    write_samples(first + k, std::vector<SampleMetrics>(rows.begin() + k, rows.begin() + j),
                  std::vector<std::string>(messages.begin() + k, messages.begin() + j));
    k = j;
  }
}

void CampaignFile::set_complete(bool complete) {
  file_.root().write_int_attribute("complete", complete ? 1 : 0);
  file_.flush();
}

bool CampaignFile::has_worst_case() const {
  return file_.root().contains(kWorstCase);
}

namespace {

/// `g`/metrics/<name>: the metrics of a list of points, laid out as /metrics.
void write_point_metrics(H5Group& g, const std::vector<const SampleMetrics*>& rows) {
  H5Group metrics = g.create_group("metrics");
  const auto n = static_cast<hsize_t>(rows.size());
  for (const MetricInfo& m : kMetrics) {
    std::vector<double> buf;
    for (const SampleMetrics* r : rows)
      for (int c = 0; c < m.cols; ++c)
        buf.push_back(r->at(static_cast<Metric>(&m - kMetrics.data()), c));
    H5Dataset d = m.cols == 1 ? metrics.write_dataset(m.name, buf.data(), n)
                              : metrics.write_dataset(m.name, buf.data(), n, static_cast<hsize_t>(m.cols));
    d.write_string_attribute("units", m.units);
    if (m.cols > 1) d.write_strings_attribute("columns", column_names(m.column_set));
  }
}

/// `g`/<prefix>status and <prefix>message: the points' statuses (codes as /samples/status) and
/// failure reasons, beside their metrics.
void write_point_status(H5Group& g, const std::string& prefix, const std::vector<std::int64_t>& status,
                        const std::vector<std::string>& messages) {
  const auto n = static_cast<hsize_t>(status.size());
  H5Dataset st = g.write_dataset(prefix + "status", status.data(), n);
  st.write_strings_attribute("codes", status_names());
  st.write_strings_attribute("classes", status_classes());
  st.write_string_attribute("description", "index into the attribute codes");
  g.create_fixed_strings(prefix + "message", n, kMessageWidth).write_string_rows(0, messages);
}

/// /worst_case/<objective>/metrics/<name>: the runs' best points' metrics, laid out as /metrics,
/// with their statuses and messages (best_status, best_message) and the starts' statuses.
void write_run_metrics(H5Group& g, const std::vector<WorstCaseRun>& runs) {
  std::vector<const SampleMetrics*> rows;
  std::vector<std::int64_t> status, start_status;
  std::vector<std::string> messages;
  for (const WorstCaseRun& r : runs) {
    rows.push_back(&r.best_metrics);
    status.push_back(static_cast<std::int64_t>(r.best_metrics.status));
    start_status.push_back(static_cast<std::int64_t>(r.start_status));
    messages.push_back(r.best_message);
  }
  write_point_metrics(g, rows);
  write_point_status(g, "best_", status, messages);
  g.write_dataset("start_status", start_status.data(), static_cast<hsize_t>(start_status.size()))
      .write_strings_attribute("codes", status_names());
}

/// /worst_case/corners: the structured corners, their points and metrics.
void write_corners(H5Group& wc, const std::vector<WorstCaseCorner>& corners) {
  if (corners.empty()) return;
  H5Group g = wc.create_group("corners");
  g.write_string_attribute("description", "structured corners of the parameter box: each group m, I, l, d at "
                                          "its lower (-) or upper (+) bound, initial error 0");
  std::vector<std::string> labels, messages;
  std::vector<double> points;
  std::vector<const SampleMetrics*> rows;
  std::vector<std::int64_t> status;
  for (const WorstCaseCorner& c : corners) {
    labels.push_back(c.label);
    points.insert(points.end(), c.point.begin(), c.point.end());
    rows.push_back(&c.metrics);
    status.push_back(static_cast<std::int64_t>(c.metrics.status));
    messages.push_back(c.message);
  }
  g.write_strings_attribute("labels", labels);
  g.write_dataset("points", points.data(), static_cast<hsize_t>(corners.size()), kNumSampled)
      .write_strings_attribute("columns", {kSampledNames.begin(), kSampledNames.end()});
  write_point_metrics(g, rows);
  write_point_status(g, "", status, messages);
}

void write_worst_case_group(H5Group& root, const WorstCaseSearch& search) {
  H5Group wc = root.create_group(kWorstCase);
  wc.write_string_attribute("description",
                            "the structured corners, then a search (attribute method) from the "
                            "worst samples and corners of each objective (src/campaign/README.md, "
                            "Worst-case search)");
  wc.write_string_attribute("method", search.method);
  write_corners(wc, search.corners);
  wc.write_int_attribute("starts", search.starts);
  wc.write_int_attribute("held_evaluations", search.held_evaluations);
  wc.write_int_attribute("budget", search.budget);
  wc.write_string_attribute("metrics", metric_layout());
  std::vector<std::string> names;
  for (const WorstCaseObjective& o : search.objectives)
    names.push_back(o.name);
  wc.write_strings_attribute("objectives", names);
  for (const WorstCaseObjective& o : search.objectives) {
    H5Group g = wc.create_group(o.name);
    g.write_string_attribute("description", o.description);
    const auto n = static_cast<hsize_t>(o.runs.size());
    g.write_int_attribute("runs", static_cast<std::int64_t>(n));
    g.write_int_attribute("sampled_failures", o.sampled_failures);
    if (!std::isnan(o.corner_max)) {
      g.write_double_attribute("corner_max", o.corner_max);
      g.write_int_attribute("corner_best", o.corner_best);
    }
    // No sample with a closed loop: nothing searched, no NaN stored.
    if (std::isnan(o.sampled_max) && o.sampled_failures == 0) continue;
    // A NaN sampled max (every sample failed) is stored as -inf: the largest of no value.
    const double summary[2] = {
        std::isnan(o.sampled_max) ? -std::numeric_limits<double>::infinity() : o.sampled_max, o.searched_max};
    g.write_dataset("summary", summary, 2)
        .write_strings_attribute("columns", {"sampled_max", "searched_max"});
    if (n == 0) continue;
    std::vector<std::int64_t> start, start_corner, evaluations;
    std::vector<double> start_value, best_value, best;
    for (const WorstCaseRun& r : o.runs) {
      start.push_back(r.start_sample);
      start_corner.push_back(r.start_corner);
      evaluations.push_back(r.evaluations);
      start_value.push_back(r.start_value);
      best_value.push_back(r.best_value);
      best.insert(best.end(), r.best.begin(), r.best.end());
    }
    g.write_dataset("start_sample", start.data(), n);
    g.write_dataset("start_corner", start_corner.data(), n);
    g.write_dataset("start_value", start_value.data(), n);
    g.write_dataset("best_value", best_value.data(), n);
    g.write_dataset("evaluations", evaluations.data(), n);
    g.write_dataset("best_point", best.data(), n, kNumSampled)
        .write_strings_attribute("columns", {kSampledNames.begin(), kSampledNames.end()});
    write_run_metrics(g, o.runs);
  }
}

} // namespace

namespace {

/// A /worst_case dataset of another size than its group says is a damaged file (issue #31):
/// refused with the dataset named, before any value of it is used.
void require_values(std::size_t have, std::size_t want, const std::string& where) {
  if (have != want)
    throw CampaignMismatch(where + ": " + std::to_string(have) + " values, not " + std::to_string(want) +
                           " (a damaged file?)");
}

/// A stored index (sample or corner; -1 = none) outside [-1, count).
void require_index(std::int64_t value, std::int64_t count, const std::string& what,
                   const std::string& where) {
  if (value < -1 || value >= count)
    throw CampaignMismatch(where + ": " + what + " " + std::to_string(value) + " is outside -1.." +
                           std::to_string(count - 1) + " (a damaged file?)");
}

} // namespace

WorstCaseSearch CampaignFile::read_worst_case() const {
  const H5Group wc = file_.root().open_group(kWorstCase);
  WorstCaseSearch search;
  search.starts = static_cast<int>(wc.read_int_attribute("starts"));
  search.budget = static_cast<int>(wc.read_int_attribute("budget"));
  const bool same_layout = wc.read_string_attribute("metrics") == metric_layout();
  const auto read_point_metrics = [same_layout](const H5Group& g, std::vector<SampleMetrics*> rows) {
    for (SampleMetrics* r : rows)
      r->values.fill(std::numeric_limits<double>::quiet_NaN());
    for (int m = 0; m < kNumMetrics && same_layout; ++m) {
      const std::string name = std::string("metrics/") + kMetrics[static_cast<size_t>(m)].name;
      const std::vector<double> v = g.read_doubles(name).values;
      const int cols = kMetrics[static_cast<size_t>(m)].cols;
      require_values(v.size(), rows.size() * static_cast<size_t>(cols), g.where() + "/" + name);
      for (size_t r = 0; r < rows.size(); ++r)
        for (int c = 0; c < cols; ++c)
          rows[r]->at(static_cast<Metric>(m), c) =
              v.at(r * static_cast<size_t>(cols) + static_cast<size_t>(c));
    }
  };
  if (wc.has_attribute("method")) search.method = wc.read_string_attribute("method");
  if (wc.has_attribute("held_evaluations"))
    search.held_evaluations = wc.read_int_attribute("held_evaluations");
  if (wc.contains("corners")) {
    const H5Group g = wc.open_group("corners");
    const std::vector<std::string> labels = g.read_strings_attribute("labels");
    const std::vector<double> points = g.read_doubles("points").values;
    require_values(points.size(), labels.size() * kNumSampled, g.where() + "/points");
    search.corners.resize(labels.size());
    std::vector<SampleMetrics*> rows;
    for (size_t c = 0; c < labels.size(); ++c) {
      search.corners[c].label = labels[c];
      std::copy(points.begin() + static_cast<std::ptrdiff_t>(c * kNumSampled),
                points.begin() + static_cast<std::ptrdiff_t>((c + 1) * kNumSampled),
                search.corners[c].point.begin());
      rows.push_back(&search.corners[c].metrics);
    }
    read_point_metrics(g, rows);
    search.has_status = g.contains("status");
    if (search.has_status) {
      const std::vector<std::int64_t> status = g.read_ints("status").values;
      require_values(status.size(), labels.size(), g.where() + "/status");
      const std::vector<std::string> messages = g.open_dataset("message").read_string_rows(0, labels.size());
      for (size_t c = 0; c < labels.size(); ++c) {
        search.corners[c].metrics.status = status_of_code(status.at(c), g.where() + "/status");
        search.corners[c].message = messages.at(c);
      }
    }
  }
  for (const std::string& name : wc.read_strings_attribute("objectives")) {
    const H5Group g = wc.open_group(name);
    WorstCaseObjective o;
    o.name = name;
    o.description = g.read_string_attribute("description");
    o.sampled_max = o.searched_max = std::numeric_limits<double>::quiet_NaN();
    if (g.has_attribute("sampled_failures")) o.sampled_failures = g.read_int_attribute("sampled_failures");
    if (g.has_attribute("corner_max")) {
      o.corner_max = g.read_double_attribute("corner_max");
      o.corner_best = static_cast<int>(g.read_int_attribute("corner_best"));
    }
    if (g.contains("summary")) {
      const std::vector<double> summary = g.read_doubles("summary").values;
      require_values(summary.size(), 2, g.where() + "/summary");
      o.sampled_max = std::isinf(summary.at(0)) && summary.at(0) < 0.0
                          ? std::numeric_limits<double>::quiet_NaN()
                          : summary.at(0);
      o.searched_max = summary.at(1);
    }
    const std::int64_t runs = g.read_int_attribute("runs");
    if (runs < 0 || runs > n_ + static_cast<std::int64_t>(search.corners.size()))
      throw CampaignMismatch(g.where() + "@runs: " + std::to_string(runs) +
                             " is not a number of runs (a damaged file?)");
    const auto n = static_cast<size_t>(runs);
    if (o.corner_best != -1 || g.has_attribute("corner_best"))
      require_index(o.corner_best, static_cast<std::int64_t>(search.corners.size()), "corner",
                    g.where() + "@corner_best");
    if (n > 0) {
      const std::vector<std::int64_t> start = g.read_ints("start_sample").values,
                                      evaluations = g.read_ints("evaluations").values;
      const std::vector<double> start_value = g.read_doubles("start_value").values,
                                best_value = g.read_doubles("best_value").values,
                                best = g.read_doubles("best_point").values;
      const std::vector<std::int64_t> start_corner =
          g.contains("start_corner") ? g.read_ints("start_corner").values : std::vector<std::int64_t>(n, -1);
      require_values(start.size(), n, g.where() + "/start_sample");
      require_values(evaluations.size(), n, g.where() + "/evaluations");
      require_values(start_value.size(), n, g.where() + "/start_value");
      require_values(best_value.size(), n, g.where() + "/best_value");
      require_values(start_corner.size(), n, g.where() + "/start_corner");
      require_values(best.size(), n * kNumSampled, g.where() + "/best_point");
      o.runs.resize(n);
      for (size_t r = 0; r < n; ++r) {
        require_index(start[r], n_, "sample", g.where() + "/start_sample");
        require_index(start_corner[r], static_cast<std::int64_t>(search.corners.size()), "corner",
                      g.where() + "/start_corner");
        WorstCaseRun& run = o.runs[r];
        run.start_sample = static_cast<long>(start.at(r));
        run.start_corner = static_cast<int>(start_corner.at(r));
        run.evaluations = static_cast<int>(evaluations.at(r));
        run.start_value = start_value.at(r);
        run.best_value = best_value.at(r);
        std::copy(best.begin() + static_cast<std::ptrdiff_t>(r * kNumSampled),
                  best.begin() + static_cast<std::ptrdiff_t>((r + 1) * kNumSampled), run.best.begin());
        run.best_metrics.values.fill(std::numeric_limits<double>::quiet_NaN());
      }
      // The best points' metrics, when this version's layout (else left NaN).
      for (int m = 0; m < kNumMetrics && same_layout; ++m) {
        const std::string name = std::string("metrics/") + kMetrics[static_cast<size_t>(m)].name;
        const std::vector<double> v = g.read_doubles(name).values;
        const int cols = kMetrics[static_cast<size_t>(m)].cols;
        require_values(v.size(), n * static_cast<size_t>(cols), g.where() + "/" + name);
        for (size_t r = 0; r < n; ++r)
          for (int c = 0; c < cols; ++c)
            o.runs[r].best_metrics.at(static_cast<Metric>(m), c) =
                v.at(r * static_cast<size_t>(cols) + static_cast<size_t>(c));
      }
      if (g.contains("best_status")) {
        const std::vector<std::int64_t> status = g.read_ints("best_status").values,
                                        start_status = g.read_ints("start_status").values;
        require_values(status.size(), n, g.where() + "/best_status");
        require_values(start_status.size(), n, g.where() + "/start_status");
        const std::vector<std::string> messages = g.open_dataset("best_message").read_string_rows(0, n);
        for (size_t r = 0; r < n; ++r) {
          o.runs[r].best_metrics.status = status_of_code(status.at(r), g.where() + "/best_status");
          o.runs[r].start_status = status_of_code(start_status.at(r), g.where() + "/start_status");
          o.runs[r].best_message = messages.at(r);
        }
      } else {
        search.has_status = false;
      }
    }
    search.objectives.push_back(std::move(o));
  }
  return search;
}

namespace {

/// The campaign file at `path` with its group `name` written anew by write(root): a copy with
/// the group replaced is renamed over the file (write_file_atomically), so a kill leaves either
/// the file as it was or the file with all of the new group.
template <class Write> void replace_group(const std::string& path, const char* name, Write&& write) {
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        std::filesystem::copy_file(path, tmp, std::filesystem::copy_options::overwrite_existing);
        H5File file = H5File::open(tmp, H5File::Access::kReadWrite);
        {
          H5Group root = file.root();
          if (root.contains(name) && H5Ldelete(root.id(), name, H5P_DEFAULT) < 0)
            throw std::runtime_error(std::string("cannot replace /") + name + " in " + tmp);
          write(root);
        }
        file.flush();
        file.close(); // every object closed: the copy is complete on disk before it replaces `path`
      },
      true);
}

/// The datasets a run writes, sample by sample (write_samples): every other dataset is written
/// when the file is created.
std::vector<std::string> written_datasets(const H5Group& root) {
  std::vector<std::string> names{kStatus, kMessage};
  for (const MetricInfo& m : kMetrics)
    if (root.contains(std::string("metrics/") + m.name)) names.push_back(std::string("metrics/") + m.name);
  return names;
}

} // namespace

std::vector<std::pair<long, long>> CampaignFile::torn_rows(const std::string& path) {
  std::map<long, long> torn; // first -> last
  const H5File file = H5File::open(path);
  if (!file.checksummed()) return {};
  const H5Group root = file.root();
  for (const std::string& name : written_datasets(root)) {
    if (!root.contains(name)) continue;
    for (const auto& [first, last] : root.open_dataset(name).damaged_chunk_rows()) {
      long& end = torn[static_cast<long>(first)];
      end = std::max(end, static_cast<long>(last));
    }
  }
  return {torn.begin(), torn.end()};
}

void CampaignFile::mark_pending(const std::string& path, const std::vector<std::pair<long, long>>& rows,
                                const std::function<void(const std::string& copy)>& accept) {
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        std::filesystem::copy_file(path, tmp, std::filesystem::copy_options::overwrite_existing);
        {
          H5File file = H5File::open(tmp, H5File::Access::kReadWrite);
          {
            H5Group root = file.root();
            for (const std::string& name : written_datasets(root)) {
              H5Dataset d = root.open_dataset(name);
              for (const auto& [first, last] : rows)
                d.refill_rows(static_cast<hsize_t>(first), static_cast<hsize_t>(last - first));
            }
          }
          file.flush();
          file.close();
        }
        accept(tmp);
      },
      true);
}

void CampaignFile::store_worst_case(const std::string& path, const WorstCaseSearch& search) {
  replace_group(path, kWorstCase, [&](H5Group& root) { write_worst_case_group(root, search); });
}

// --- groups the layers above store beside the samples ----------------------------------------

bool CampaignFile::has_group(const std::string& name) const {
  return file_.root().contains(name);
}

void CampaignFile::store_group(const std::string& path, const std::string& name,
                               const std::function<void(H5Group& root)>& write) {
  replace_group(path, name.c_str(), [&](H5Group& root) { write(root); });
}

} // namespace bipedmc
