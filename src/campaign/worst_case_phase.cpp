#include "campaign/worst_case_phase.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/worst_case_search.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/thread_count.hpp"
#include "io/build_attributes.hpp"

namespace bipedmc {

double tracking_ratio(const CampaignStudy& study, const SampleMetrics& m) {
  double r = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < kNumCoords; ++i) {
    const double bound = 2.0 * study.controller.epsilon[i] / (std::exp(1.0) * study.controller.Lambda[i]);
    const double v = m.at(kMaxAbsE, i) / bound;
    if (!std::isnan(v)) r = std::isnan(r) ? v : std::max(r, v);
  }
  return r;
}

namespace {

/// The wall time is a measurement: stored as 0 so that the search is bit-identical.
SampleMetrics without_wall_time(SampleMetrics m) {
  m.at(kWallTime) = 0.0;
  return m;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

} // namespace

double held_value(const SearchObjectiveInfo& objective, const SampleMetrics& held) {
  if (is_design_failure(held.status)) return std::numeric_limits<double>::quiet_NaN();
  if (is_closed_loop_failure(held.status) && !is_contact_failure(held.status)) return kInf;
  return objective.f(held);
}

const char* const kSearchMethod = "nlopt DIRECT-L + BOBYQA from the worst start, BOBYQA from the others";

std::vector<SearchObjectiveInfo> search_objectives(const CampaignStudy& study) {
  return {
      {"tracking_ratio",
       "max_i max|e_i| / (2 eps_i / (e Lambda_i)), the tracking error relative to its bound",
       [&study](const SampleMetrics& m) { return tracking_ratio(study, m); }},
      {"mu_required", "required friction coefficient",
       [](const SampleMetrics& m) { return m.at(kMuRequired); }},
      {"normal_force_deficit",
       "minus the smaller normal force of the two feet [N] (larger: closer to unloading)",
       [](const SampleMetrics& m) { return -std::min(m.at(kMinNormalForce, 0), m.at(kMinNormalForce, 1)); }},
      {"peak_tau", "largest peak |tau_j| over the actuators [N m]",
       [](const SampleMetrics& m) {
         double v = m.at(kPeakTau, 0);
         for (int j = 1; j < kNumActuators; ++j)
           v = std::max(v, m.at(kPeakTau, j));
         return v;
       }},
      {"nu_realized", "largest realized nu_i of (20) (>= 1: the Lyapunov argument fails)",
       [](const SampleMetrics& m) {
         return std::max({m.at(kNuRealized, 0), m.at(kNuRealized, 1), m.at(kNuRealized, 2)});
       }},
  };
}

WorstCaseSearch search_worst_cases(const CampaignData& d, int threads, bool progress) {
  require_current_layout(d, "search it");
  const CampaignStudy& study = d.study;
  const Sampler sampler(study.campaign.design, study.uncertainty, d.n, d.id.seed);
  threads = thread_count(threads);
  WorstCaseSearch out;
  out.starts = study.campaign.worst_case_starts;
  out.budget = study.campaign.worst_case_evaluations;
  out.method = kSearchMethod;

  // The structured corners, always evaluated (in parallel, each a pure function of the box).
  // Each is stored as the robot runs (its status, message and the metrics up to a failure) and
  // ranked with the contact held (held_value).
  out.corners.resize(kNumStructuredCorners);
  std::vector<SampleMetrics> corner_held(kNumStructuredCorners);
  parallel_for_samples(kNumStructuredCorners, LoopSchedule{threads, 1}, [&](long c) {
    WorstCaseCorner& corner = out.corners[static_cast<size_t>(c)];
    corner.label = corner_label(static_cast<int>(c));
    corner.point = structured_corner(study.uncertainty, static_cast<int>(c));
    const PointEvaluation e = evaluate_point(study, corner.point);
    corner.metrics = without_wall_time(e.metrics);
    corner.message = e.message;
    corner_held[static_cast<size_t>(c)] = e.held;
  });

  // Per objective: the samples and corners ranked by their value (largest first, samples
  // before corners, each in index order, for ties); the search starts from the best few.  Every
  // sample is ranked as the search ranks a point (held_value): a sample that slipped or lost
  // contact by its value with the contact held, simulated again here from its own sensing
  // stream (its stored metrics end at the failure); another closed-loop failure ranks beyond
  // every value (+inf: not a start); a design failure not at all (src/campaign/README.md,
  // "Failures").  The ranking is then the same whatever ground_mu is.
  // The samples are streamed block by block (for_each_sample_block): each objective keeps its
  // best `starts` samples only, which are the samples among the best `starts` of samples and
  // corners together, so the ranking is that of every sample without holding them all.
  struct Start {
    size_t objective;
    long sample;
    int corner;
    double value;
    std::array<double, kNumSampled> point;
    bool global = false;     ///< the objective's worst start: DIRECT-L then BOBYQA; the others BOBYQA
    SampleMetrics metrics{}; ///< a sample start's metrics (wall time included, as stored)
    FactorValues factors = no_factors(); ///< a sample start's implementation factors
    std::string message{};               ///< a sample start's stored failure reason
  };
  const auto by_value = [](const Start& a, const Start& b) { return a.value > b.value; };
  const std::vector<SearchObjectiveInfo> objectives = search_objectives(study);
  const size_t keep = static_cast<size_t>(std::max(study.campaign.worst_case_starts, 0));
  std::vector<std::vector<Start>> best(objectives.size()); // per objective, ranked, at most `keep`
  std::vector<double> sampled_max(objectives.size(), std::numeric_limits<double>::quiet_NaN());
  long sampled_failures = 0;
  for_each_sample_block(d, [&](const CampaignData& block) {
    // The block's contact failures with the contact held, in parallel (pure functions of the sample).
    std::vector<long> held_rows;
    for (long r = 0; r < block.rows(); ++r) {
      const std::optional<SimStatus> status = status_of(block.status[static_cast<size_t>(r)]);
      if (status && is_contact_failure(*status)) held_rows.push_back(r);
    }
    std::vector<SampleMetrics> held(held_rows.size());
    parallel_for_samples(static_cast<long>(held_rows.size()), LoopSchedule{threads, 1}, [&](long q) {
      const long r = held_rows[static_cast<size_t>(q)];
      CampaignStudy at_sample = study;
      at_sample.implementation = with_factors(study.implementation, block.factor_values(r));
      held[static_cast<size_t>(q)] =
          evaluate_point(at_sample, block.sample(r), static_cast<std::uint64_t>(block.first + r)).held;
    });
    out.held_evaluations += static_cast<long>(held_rows.size());
    size_t next_held = 0;
    for (long r = 0; r < block.rows(); ++r) {
      const std::optional<SimStatus> stored = status_of(block.status[static_cast<size_t>(r)]);
      if (!stored) continue; // pending (none in a complete file)
      const SimStatus status = *stored;
      if (is_design_failure(status)) continue;
      sampled_failures += is_closed_loop_failure(status) ? 1 : 0;
      const SampleMetrics m = block.sample_metrics(r);
      const SampleMetrics* ranked_by = &m;
      if (is_contact_failure(status)) ranked_by = &held[next_held++];
      for (size_t k = 0; k < objectives.size(); ++k) {
        const double v = held_value(objectives[k], *ranked_by);
        if (!std::isfinite(v)) continue;
        sampled_max[k] = std::isnan(sampled_max[k]) ? v : std::max(sampled_max[k], v);
        std::vector<Start>& b = best[k];
        if (b.size() == keep && (keep == 0 || !(v > b.back().value))) continue; // ties: earlier sample
        Start s{k, block.first + r, -1, v, block.sample(r)};
        s.metrics = m;
        s.factors = block.factor_values(r);
        s.message = block.messages[static_cast<size_t>(r)];
        b.insert(std::upper_bound(b.begin(), b.end(), s, by_value), s);
        if (b.size() > keep) b.pop_back();
      }
    }
  });
  std::vector<Start> starts;
  for (size_t k = 0; k < objectives.size(); ++k) {
    const SearchObjectiveInfo& obj = objectives[k];
    std::vector<Start> ranked = std::move(best[k]);
    WorstCaseObjective o;
    o.name = obj.name;
    o.description = obj.description;
    o.sampled_max = sampled_max[k];
    o.sampled_failures = sampled_failures;
    for (int c = 0; c < kNumStructuredCorners; ++c) {
      const double v = held_value(obj, corner_held[static_cast<size_t>(c)]);
      if (std::isnan(v)) continue;
      if (o.corner_best < 0 || v > o.corner_max) o.corner_max = v, o.corner_best = c;
      if (std::isfinite(v)) ranked.push_back({k, -1, c, v, out.corners[static_cast<size_t>(c)].point});
    }
    o.searched_max = o.sampled_max;
    if (!std::isnan(o.corner_max))
      o.searched_max = std::isnan(o.searched_max) ? o.corner_max : std::max(o.searched_max, o.corner_max);
    std::stable_sort(ranked.begin(), ranked.end(), by_value);
    const int n = std::min<int>(study.campaign.worst_case_starts, static_cast<int>(ranked.size()));
    // A sample with a value is needed to search at all (as before the corners): no NaN stored.
    if (!std::isnan(o.sampled_max) && n > 0) {
      ranked.front().global = true;
      starts.insert(starts.end(), ranked.begin(), ranked.begin() + n);
    }
    out.objectives.push_back(std::move(o));
  }

  // Every (objective, start) run in parallel: each is serial and deterministic, so the result
  // does not depend on the thread count.  A stop request ends the runs in flight early and
  // skips the others (the caller then stores nothing).
  std::vector<SearchResult> results(starts.size());
  const auto stop = [] { return g_stop_signal.load() != 0; };
  Progress bar(static_cast<long>(starts.size()), progress, stderr, "search runs");
  parallel_for_samples(static_cast<long>(starts.size()), LoopSchedule{threads, 1}, [&](long q) {
    if (stop()) return;
    const Start& s = starts[static_cast<size_t>(q)];
    // The implementation factors stay at the start sample's values (a corner: the study's own).
    CampaignStudy at_start = study;
    if (s.sample >= 0) at_start.implementation = with_factors(study.implementation, s.factors);
    const SearchObjectiveInfo& obj = objectives[s.objective];
    results[static_cast<size_t>(q)] = nlopt_worst_case_search(
        at_start, sampler, s.sample, s.point, s.value,
        [&obj](const SampleMetrics& m) { return held_value(obj, m); }, study.campaign.worst_case_evaluations,
        stop, s.global);
    bar.tick();
  });
  if (!stop() && !starts.empty()) bar.finish_ticks(); // no runs (worst_case_starts = 0): no line
  for (size_t q = 0; q < starts.size(); ++q) {
    const Start& s = starts[q];
    const SearchResult& r = results[q];
    WorstCaseObjective& o = out.objectives[s.objective];
    WorstCaseRun run;
    run.start_sample = s.sample;
    run.start_corner = s.corner;
    run.start_value = s.value;
    run.start_status =
        s.corner >= 0 ? out.corners[static_cast<size_t>(s.corner)].metrics.status : s.metrics.status;
    run.best_value = r.moved ? r.best_value : s.value;
    run.evaluations = r.evaluations;
    run.best = r.moved ? r.best : s.point;
    run.best_metrics = without_wall_time(r.moved         ? r.best_metrics
                                         : s.corner >= 0 ? out.corners[static_cast<size_t>(s.corner)].metrics
                                                         : s.metrics);
    run.best_message = r.moved         ? r.best_message
                       : s.corner >= 0 ? out.corners[static_cast<size_t>(s.corner)].message
                                       : s.message;
    o.runs.push_back(run);
    if (!std::isnan(run.best_value))
      o.searched_max = std::isnan(o.searched_max) ? run.best_value : std::max(o.searched_max, run.best_value);
  }
  return out;
}

WorstCaseSearch add_worst_case_search(const std::string& path, int threads, bool progress) {
  WorstCaseSearch search;
  {
    const CampaignData d = load_campaign_header(path); // the samples streamed: memory flat in N
    // The corners and runs are simulated by this build: stored beside samples of another
    // instruction set, the file would not be the one its campaign gives (a rounding-level
    // difference, refused as campaign --resume refuses it).
    if (d.id.isa != kBuildIsa)
      throw CampaignMismatch(
          another_isa_reason(path, d.id.isa, kBuildIsa, "worst-case search", "campaign", "search"));
    if (d.counts.done != d.n)
      throw CampaignRefused(path + " has " + std::to_string(d.n - d.counts.done) +
                            " pending samples: complete it (campaign --resume, merge) before the search");
    search = search_worst_cases(d, threads, progress);
  }
  if (const int signal = g_stop_signal.load(); signal != 0) throw SearchInterrupted(signal);
  CampaignFile::store_worst_case(path, search);
  return search;
}

} // namespace bipedmc
