#include "synthesis/structure_choices.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>

#include "base/errors.hpp"
#include "campaign/worst_case_phase.hpp"
#include "exec/stop_signal.hpp"

namespace bipedmc::synthesis {

namespace {

std::string fmt(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

template <class T, std::size_t N> T choice_of(const Choices<T, N>& table, const std::string& name) {
  for (const auto& [n, v] : table)
    if (name == n) return v;
  throw std::logic_error("structure_choices: unknown name " + name); // the reader checked the names
}

StructureRun run_of(const Structure& s, const SynthesisResult& r) {
  StructureRun x;
  x.structure = s;
  x.certified = r.certified;
  const Iteration* last = r.oa.last();
  x.objective = last != nullptr ? last->objective : std::numeric_limits<double>::quiet_NaN();
  x.y = r.y;
  x.iterations = static_cast<int>(r.oa.iterations.size());
  x.simulations = r.simulations;
  x.violation = -std::numeric_limits<double>::infinity();
  if (last != nullptr)
    for (double w : last->adversary.worst) {
      x.violated += w > 0.0 ? 1 : 0;
      x.violation = std::max(x.violation, w);
    }
  if (!std::isfinite(x.violation)) x.violation = 0.0;
  return x;
}

bool same_structure(const Structure& a, const Structure& b) {
  return a.distribution == b.distribution && a.integral_start == b.integral_start;
}

} // namespace

std::string structure_label(const Structure& s) {
  return std::string(to_string(s.distribution)) + ", integral_start " + to_string(s.integral_start);
}

bool structures_requested(const SynthesisConfig& c) {
  return !c.distributions.empty() || !c.integral_starts.empty();
}

std::vector<Structure> structures(const CampaignStudy& study, const SynthesisConfig& c) {
  std::vector<TorqueDistribution> d;
  for (const std::string& n : c.distributions)
    d.push_back(choice_of(kTorqueDistributionChoices, n));
  if (d.empty()) d.push_back(study.controller.distribution);
  std::vector<IntegralStart> i;
  for (const std::string& n : c.integral_starts)
    i.push_back(choice_of(kIntegralStartChoices, n));
  if (i.empty()) i.push_back(study.controller.integral_start);
  std::vector<Structure> out;
  for (TorqueDistribution a : d)
    for (IntegralStart b : i)
      out.push_back(Structure{a, b});
  return out;
}

CampaignStudy study_with_structure(const CampaignStudy& study, const Structure& s) {
  CampaignStudy x = study;
  x.controller.distribution = s.distribution;
  x.controller.integral_start = s.integral_start;
  return x;
}

int choose_structure(const std::vector<StructureRun>& runs) {
  int best = -1;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (best < 0) {
      best = static_cast<int>(i);
      continue;
    }
    const StructureRun& a = runs[i];
    const StructureRun& b = runs[static_cast<size_t>(best)];
    bool better = false;
    if (a.certified != b.certified)
      better = a.certified;
    else if (a.certified)
      better = a.objective < b.objective;
    else
      better = a.violated != b.violated     ? a.violated < b.violated
               : a.violation != b.violation ? a.violation < b.violation
                                            : a.objective < b.objective;
    if (better) best = static_cast<int>(i);
  }
  return best;
}

StructureOutcome synthesize_structures(const CampaignStudy& study, const SynthesisConfig& c,
                                       const MarginConfig& mc, const SynthesisOptions& o,
                                       const StructureCheckpoint& checkpoint, const StructureSet* resume) {
  validate_synthesis(study, c);
  SynthesisConfig one = c; // each run: the synthesis of one structure
  one.distributions.clear();
  one.integral_starts.clear();
  SynthesisOptions po = o;
  po.verify = false;
  po.checkpoint = nullptr;
  const std::vector<Structure> all = structures(study, c);
  StructureOutcome out;
  StructureSet& set = out.set;
  std::optional<SynthesisResult> chosen_run;
  int chosen_index = -1;
  for (size_t i = 0; i < all.size(); ++i) {
    if (resume != nullptr && i < resume->runs.size()) {
      if (!same_structure(resume->runs[i].structure, all[i]))
        throw InputError("the structures of the file to resume differ from this study's at run " +
                         std::to_string(i) + ": use --force to start anew");
      set.runs.push_back(resume->runs[i]);
    } else {
      if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
      const SynthesisResult r = synthesize(study_with_structure(study, all[i]), one, mc, po);
      set.runs.push_back(run_of(all[i], r));
      if (choose_structure(set.runs) == static_cast<int>(i))
        chosen_run = r, chosen_index = static_cast<int>(i);
      if (o.progress)
        std::fprintf(stderr, "synthesize: %s: %s (J = %s, %d iteration(s), %ld simulations)\n",
                     structure_label(all[i]).c_str(), r.certified ? "certified" : "not certified",
                     fmt(set.runs.back().objective).c_str(), set.runs.back().iterations, r.simulations);
      if (checkpoint) {
        set.chosen = choose_structure(set.runs);
        checkpoint(set, r);
      }
    }
    set.simulations += set.runs.back().simulations;
  }
  set.chosen = choose_structure(set.runs);
  if (!chosen_run || chosen_index != set.chosen) // a run of the interrupted enumeration: again
    chosen_run = synthesize(study_with_structure(study, all[static_cast<size_t>(set.chosen)]), one, mc, po);
  out.result = *chosen_run;
  CampaignStudy sy = study_with_structure(study, all[static_cast<size_t>(set.chosen)]);
  sy.controller = out.result.gains; // the run's gains carry its structure
  sy.implementation.velocity_filter = out.result.velocity_filter;
  out.result.verification = verify_gains(sy, c, mc, o, out.result.certified);
  out.result.simulations = set.simulations + out.result.verification.simulations;
  out.result.complete = true;
  set.complete = true;
  return out;
}

std::string structures_summary(const StructureSet& s) {
  std::ostringstream o;
  o << "structures      " << s.runs.size() << " syntheses, " << s.simulations << " simulations\n";
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const StructureRun& r = s.runs[i];
    o << "  " << structure_label(r.structure) << ": "
      << (r.certified ? "certified"
                      : std::to_string(r.violated) + " requirement(s) violated, worst " + fmt(r.violation) +
                            " limits")
      << ", J = " << fmt(r.objective) << ", " << r.iterations << " iteration(s), " << r.simulations
      << " simulations" << (static_cast<int>(i) == s.chosen ? "  <- chosen" : "") << "\n";
  }
  return o.str();
}

} // namespace bipedmc::synthesis
