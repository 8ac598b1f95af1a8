#include "app/replay.hpp"

#include <algorithm>

#include "base/errors.hpp"
#include "campaign/campaign_data.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/sample_evaluation.hpp"
#include "io/hdf5_file.hpp"
#include "io/simulation_writer.hpp"
#include "io/study_file.hpp"
#include "sim/sensor.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {

namespace {

/// Simulates `r.values` with `r.factors` on the noise stream (seed, `stream_index`) of `base`
/// and records the point's plant and implementation in r.study.
void run(Replay& r, const StudyConfig& base, std::uint64_t stream_index) {
  r.study = base;
  r.result = simulate_sample(base, base.uncertainty, r.values, r.factors, nullptr,
                             SensingStream{r.seed, stream_index});
  const Scenario replayed = scenario_for_sample(base, base.uncertainty, r.values, r.factors);
  r.study.perturbation = replayed.perturbation; // the replay file records the sample's plant
  r.study.initial = replayed.initial;
  r.study.implementation = replayed.implementation; // and its implementation factors
}

} // namespace

Replay replay_point(const CampaignData& d, const ReplayRequest& request) {
  if ((request.sample >= 0) == !request.worst.empty())
    throw UsageError("a replay needs exactly one of a sample index and a worst point's objective");
  Replay r;
  r.from = d.path;
  r.request = request;
  r.samples = d.n;
  r.seed = d.id.seed;
  r.design = d.id.design;
  r.study_hash = d.id.study_hash;
  r.factor_ids = d.factor_ids;
  if (request.sample >= 0) {
    if (request.sample >= d.n)
      throw UsageError("sample " + std::to_string(request.sample) + " is outside the campaign's " +
                       std::to_string(d.n) + " samples (0 .. " + std::to_string(d.n - 1) + ")");
    if (d.rows() != d.n || d.first != 0)
      throw UsageError(d.path + ": the campaign was read without its samples (load_campaign reads them)");
    r.values = d.sample(request.sample);
    r.factors = d.factor_values(request.sample); // the stored values: the row, bit for bit
    r.what = "sample " + std::to_string(request.sample);
  } else {
    const WorstCaseRun* best = nullptr;
    std::string names;
    if (d.worst_case) {
      for (const WorstCaseObjective& o : d.worst_case->objectives) {
        names += (names.empty() ? "" : ", ") + o.name;
        if (o.name == request.worst) best = best_run(o);
      }
    }
    if (best == nullptr)
      throw UsageError((d.path.empty() ? std::string("the campaign") : d.path) +
                       " has no searched worst point '" + request.worst + "'" +
                       (names.empty() ? std::string(" (no /worst_case: bipedmc search adds it)")
                                      : " (stored: " + names + ")"));
    r.values = best->best;
    // The search held the implementation factors at its start sample's (a corner: the study's).
    if (best->start_sample >= 0 && best->start_sample < d.rows())
      r.factors = d.factor_values(best->start_sample);
    r.what = "worst " + request.worst;
  }
  // The whole stored study (d.study keeps its campaign part): a point written as a study file
  // (simulate --write-study) keeps the file's [tune], [design] and [margin] too.
  StudyConfig base = parse_study(d.study_text, d.study_path);
  static_cast<CampaignStudy&>(base) = d.study;
  // The sensing noise of campaign sample i (a worst point is no sample: index 0).
  run(r, base, static_cast<std::uint64_t>(std::max(request.sample, 0L)));
  return r;
}

Replay replay_study_sample(const StudyConfig& study, long sample, long samples,
                           std::optional<std::uint64_t> seed) {
  if (sample < 0)
    throw UsageError("sample " + std::to_string(sample) + " is negative: a campaign sample is 0 .. N - 1");
  // The 26 values are a pure function of (study, seed, N, i).  LHS and the corners design depend
  // on N: without the campaign's N the study's could silently replay another plant.
  const SamplingDesign design = study.campaign.design;
  if (samples == 0 && (design == SamplingDesign::kLatinHypercube || design == SamplingDesign::kCorners))
    throw UsageError("a replay of sample " + std::to_string(sample) + " with the " + to_string(design) +
                     " design needs --samples N (in Python samples=N), the campaign's N: its points depend "
                     "on it; or replay from the campaign file");
  CampaignOptions campaign;
  campaign.samples = samples;
  const long n = campaign_samples(study, campaign);
  if (sample < 0 || sample >= n)
    throw UsageError("sample " + std::to_string(sample) + " is outside the campaign's " + std::to_string(n) +
                     " samples (0 .. " + std::to_string(n - 1) + ")");
  const Sampler sampler(design, study.uncertainty, n, seed ? *seed : study.campaign.seed);
  Replay r;
  r.request.sample = sample;
  r.samples = n;
  r.seed = sampler.seed();
  r.design = to_string(design);
  r.factor_ids = sampler.varied_factors();
  r.values = sampler.sample(sample);
  r.factors = sampler.factor_values(sample);
  r.what = "sample " + std::to_string(sample);
  run(r, study, static_cast<std::uint64_t>(sample));
  return r;
}

Replay replay_study(const StudyConfig& study, std::uint64_t seed) {
  Replay r;
  r.study = study;
  r.seed = seed;
  r.what = "study";
  r.result = simulate(study, SensingStream{seed, 0});
  return r;
}

Replay replay_values(const StudyConfig& study, const std::array<double, kNumSampled>& values,
                     std::uint64_t seed) {
  Replay r;
  r.seed = seed;
  r.values = values;
  r.what = "point";
  run(r, study, 0);
  return r;
}

void write_replay(const std::string& path, const Replay& r) {
  write_simulation(path, r.study, r.result);
  if (r.from.empty()) return;
  try {
    // Which campaign point this is (the file is complete before; these attributes are added).
    H5File f = H5File::open(path, H5File::Access::kReadWrite);
    H5Group root = f.root();
    root.write_string_attribute("replay_of", r.from);
    root.write_string_attribute("replay_point", r.what);
    root.write_int_attribute("replay_sample", r.request.sample);
    root.write_string_attribute("replay_worst", r.request.worst);
    root.write_int_attribute("replay_samples", r.samples);
    root.write_string_attribute("replay_seed", std::to_string(r.seed));
    root.write_string_attribute("replay_design", r.design);
    root.write_string_attribute("replay_study_hash", r.study_hash);
    root.write_doubles_attribute("replay_values", std::vector<double>(r.values.begin(), r.values.end()));
    if (!r.factor_ids.empty()) { // the sample's implementation factors, as stored in the campaign
      std::vector<std::string> names;
      std::vector<double> values;
      for (int id : r.factor_ids) {
        names.emplace_back(kFactorInfo[static_cast<size_t>(id)].name);
        values.push_back(r.factors[static_cast<size_t>(id)]);
      }
      root.write_strings_attribute("replay_factor_names", names);
      root.write_doubles_attribute("replay_factor_values", values);
    }
    f.flush();
  } catch (const OutputError&) {
    throw;
  } catch (const std::exception& e) {
    throw OutputError(path, e.what());
  }
}

} // namespace bipedmc
