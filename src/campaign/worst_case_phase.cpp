#include "campaign/worst_case_phase.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/worst_case_search.hpp"
#include "exec/thread_count.hpp"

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

} // namespace

WorstCaseSearch search_worst_cases(const CampaignData& d, int threads) {
  require_current_layout(d, "search it");
  const CampaignStudy& study = d.study;
  const Sampler sampler(study.campaign.design, study.uncertainty, d.n, d.id.seed);
  threads = thread_count(threads);
  struct Objective {
    const char* name;
    const char* description;
    SearchObjective f;
  };
  const Objective objectives[] = {
      {"tracking_ratio",
       "max_i max|e_i| / (2 eps_i / (e Lambda_i)), the tracking error relative to its bound",
       [&study](const SampleMetrics& m) { return tracking_ratio(study, m); }},
      {"mu_required", "required friction coefficient",
       [](const SampleMetrics& m) { return m.at(kMuRequired); }},
  };
  WorstCaseSearch out;
  out.starts = study.campaign.worst_case_starts;
  out.budget = study.campaign.worst_case_evaluations;
  for (const Objective& obj : objectives) {
    // Objective value of every complete sample, from the stored metrics.
    std::vector<std::pair<double, long>> ranked;
    for (long i : d.complete) {
      const double v = obj.f(d.sample_metrics(i));
      if (std::isfinite(v)) ranked.emplace_back(v, i);
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    WorstCaseObjective o;
    o.name = obj.name;
    o.description = obj.description;
    o.sampled_max = ranked.empty() ? std::numeric_limits<double>::quiet_NaN() : ranked.front().first;
    o.searched_max = o.sampled_max;
    const int starts = std::min<int>(study.campaign.worst_case_starts, static_cast<int>(ranked.size()));
    for (int s = 0; s < starts && g_stop_signal.load() == 0; ++s) {
      const long i = ranked[static_cast<size_t>(s)].second;
      const SearchResult r =
          worst_case_search(study, sampler, i, d.sample(i), ranked[static_cast<size_t>(s)].first, obj.f,
                            study.campaign.worst_case_evaluations, threads);
      WorstCaseRun run;
      run.start_sample = i;
      run.start_value = r.start_value;
      run.best_value = r.best_value;
      run.evaluations = r.evaluations;
      run.best = r.best;
      run.best_metrics = without_wall_time(r.moved ? r.best_metrics : d.sample_metrics(i));
      o.runs.push_back(run);
      o.searched_max = std::max(o.searched_max, r.best_value);
    }
    out.objectives.push_back(std::move(o));
  }
  return out;
}

WorstCaseSearch add_worst_case_search(const std::string& path, int threads) {
  WorstCaseSearch search;
  {
    const CampaignData d = load_campaign(path);
    if (d.counts.done != d.n)
      throw CampaignRefused(path + " has " + std::to_string(d.n - d.counts.done) +
                            " pending samples: complete it (campaign --resume, merge) before the search");
    search = search_worst_cases(d, threads);
  }
  if (const int signal = g_stop_signal.load(); signal != 0) throw SearchInterrupted(signal);
  CampaignFile::store_worst_case(path, search);
  return search;
}

} // namespace bipedmc
