#include "synthesis/box_scale_front.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "base/errors.hpp"
#include "campaign/worst_case_phase.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"
#include "margin/margin.hpp"

namespace bipedmc::synthesis {

namespace {

std::string fmt(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

/// The chosen point: the largest certified k (the first of equal ones), else the smallest k.
int choose(const std::vector<FrontPoint>& p) {
  int best = -1;
  for (size_t i = 0; i < p.size(); ++i)
    if (p[i].certified && (best < 0 || p[i].k > p[static_cast<size_t>(best)].k)) best = static_cast<int>(i);
  if (best >= 0) return best;
  for (size_t i = 0; i < p.size(); ++i)
    if (best < 0 || p[i].k < p[static_cast<size_t>(best)].k) best = static_cast<int>(i);
  return best;
}

FrontPoint point_of(double k, bool bisection, const SynthesisResult& r) {
  FrontPoint p;
  p.k = k;
  p.bisection = bisection;
  p.certified = r.certified;
  p.objective = r.oa.last() != nullptr ? r.oa.last()->objective : std::numeric_limits<double>::quiet_NaN();
  p.y = r.y;
  p.iterations = static_cast<int>(r.oa.iterations.size());
  p.scenarios = static_cast<long>(r.scenarios.size());
  p.simulations = r.simulations;
  p.binding = r.certified ? -1 : r.infeasibility.requirement;
  return p;
}

} // namespace

bool front_requested(const SynthesisConfig& c) {
  return c.objective == "box_scale" || c.box_scale_lo != 1.0 || c.box_scale_hi != 1.0;
}

std::vector<double> front_grid(const SynthesisConfig& c) {
  if (c.box_scale_lo == c.box_scale_hi) return {c.box_scale_lo};
  std::vector<double> g;
  const int n = c.box_scale_points;
  for (int i = 0; i < n; ++i)
    g.push_back(i == n - 1
                    ? c.box_scale_hi
                    : c.box_scale_lo + (c.box_scale_hi - c.box_scale_lo) * static_cast<double>(i) / (n - 1));
  return g;
}

CampaignStudy study_at_box_scale(const CampaignStudy& study, double k) {
  CampaignStudy s = study;
  s.uncertainty = margin::scaled_box(study.uncertainty, k);
  return s;
}

std::vector<char> front_pareto(const std::vector<FrontPoint>& p) {
  std::vector<char> on(p.size(), 0);
  for (size_t i = 0; i < p.size(); ++i) {
    if (!p[i].certified) continue;
    bool dominated = false;
    for (size_t j = 0; j < p.size() && !dominated; ++j)
      dominated = j != i && p[j].certified && p[j].k >= p[i].k && p[j].objective <= p[i].objective &&
                  (p[j].k > p[i].k || p[j].objective < p[i].objective);
    on[i] = dominated ? 0 : 1;
  }
  return on;
}

FrontOutcome synthesize_front(const CampaignStudy& study, const SynthesisConfig& c, const MarginConfig& mc,
                              const SynthesisOptions& o, const FrontCheckpoint& checkpoint,
                              const BoxScaleFront* resume) {
  validate_synthesis(study, c);
  const std::string file = study_file_name(study);
  const double cap = margin::physical_cap(study.uncertainty, mc.lower_cap);
  if (c.box_scale_hi > cap)
    throw StudyError(file, "synthesis.box_scale",
                     "k = " + fmt(c.box_scale_hi) + " takes a symmetric lower bound -k E below -" +
                         fmt(mc.lower_cap) +
                         " (margin.lower_cap; a relative error <= -1 is unphysical): at most " + fmt(cap, 6));
  SynthesisConfig ck = c; // each point: the smallest change (box_scale) or the study's objective
  if (ck.objective == "box_scale") ck.objective = "change";
  ck.box_scale_lo = ck.box_scale_hi = 1.0;
  SynthesisOptions po = o;
  po.verify = false;
  po.checkpoint = nullptr;

  FrontOutcome out;
  BoxScaleFront& f = out.front;
  std::vector<FrontPoint> stored = resume != nullptr ? resume->points : std::vector<FrontPoint>{};
  std::optional<SynthesisResult> chosen_run; // the run of choose(f.points), when this process ran it
  int chosen_index = -1;
  size_t next = 0;
  auto run_at = [&](double k, bool bisection) -> const FrontPoint& {
    if (next < stored.size()) {
      // The interrupted run's point: the same scale, since the sequence is a function of the
      // points before it.
      if (stored[next].k != k || stored[next].bisection != bisection)
        throw InputError("the front of the file to resume ran box scale " + fmt(stored[next].k, 17) +
                         " where this study runs " + fmt(k, 17) + ": use --force to start anew");
      f.points.push_back(stored[next++]);
    } else {
      const SynthesisResult r = synthesize(study_at_box_scale(study, k), ck, mc, po);
      f.points.push_back(point_of(k, bisection, r));
      ++next;
      const int best = choose(f.points);
      if (best == static_cast<int>(f.points.size()) - 1) chosen_run = r, chosen_index = best;
      if (o.progress)
        std::fprintf(stderr, "synthesize: box scale k = %s: %s (J = %s, %d iteration(s), %ld simulations)\n",
                     fmt(k, 6).c_str(), r.certified ? "certified" : "not certified",
                     fmt(f.points.back().objective).c_str(), f.points.back().iterations, r.simulations);
      if (checkpoint) {
        f.pareto = front_pareto(f.points);
        f.chosen = choose(f.points);
        checkpoint(f, r);
      }
    }
    f.simulations += f.points.back().simulations;
    return f.points.back();
  };

  for (double k : front_grid(c))
    run_at(k, false);
  // The largest certified scale of the grid and the smallest one above it that was not.
  auto bracket = [&] {
    f.k_certified = f.k_failed = std::numeric_limits<double>::quiet_NaN();
    for (const FrontPoint& p : f.points)
      if (p.certified && !(p.k <= f.k_certified)) f.k_certified = p.k;
    for (const FrontPoint& p : f.points)
      if (!p.certified && (std::isnan(f.k_certified) || p.k > f.k_certified) && !(p.k >= f.k_failed))
        f.k_failed = p.k;
  };
  bracket();
  if (c.objective == "box_scale" && std::isfinite(f.k_certified) && std::isfinite(f.k_failed)) {
    // Bisection of the bracket: certification is monotone in k (the boxes are nested) as far as
    // the adversary's search finds the worst case.
    while (f.k_failed - f.k_certified > c.box_scale_tolerance * f.k_failed) {
      if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
      const double m = 0.5 * (f.k_certified + f.k_failed);
      if (run_at(m, true).certified)
        f.k_certified = m;
      else
        f.k_failed = m;
    }
  }
  f.pareto = front_pareto(f.points);
  f.chosen = choose(f.points);
  const FrontPoint& chosen = f.points[static_cast<size_t>(f.chosen)];
  if (!chosen_run || chosen_index != f.chosen) // a point of the interrupted run: the same run again
    chosen_run = synthesize(study_at_box_scale(study, chosen.k), ck, mc, po);
  out.result = *chosen_run;
  // The chosen gains on the study's own box, as a campaign of the written study checks them.
  CampaignStudy sy = study;
  sy.controller = out.result.gains;
  sy.implementation.velocity_filter = out.result.velocity_filter;
  out.result.verification = verify_gains(sy, c, mc, o, out.result.certified);
  out.result.simulations = f.simulations + out.result.verification.simulations;
  out.result.complete = true;
  f.complete = true;
  return out;
}

std::string front_summary(const SynthesisConfig& c, const BoxScaleFront& f) {
  std::ostringstream s;
  const std::string j = c.objective == "box_scale" ? "change" : c.objective;
  s << "box scale front (" << f.points.size() << " syntheses, " << f.simulations << " simulations; J = " << j
    << ")\n";
  s << "  k          certified  J           iterations  scenarios  simulations  front\n";
  for (size_t i = 0; i < f.points.size(); ++i) {
    const FrontPoint& p = f.points[i];
    char line[200];
    std::snprintf(line, sizeof line, "  %-10s %-10s %-11s %-11d %-10ld %-12ld %s%s\n", fmt(p.k, 6).c_str(),
                  p.certified ? "yes" : "no", fmt(p.objective).c_str(), p.iterations, p.scenarios,
                  p.simulations, f.pareto.size() == f.points.size() && f.pareto[i] ? "pareto" : "",
                  static_cast<int>(i) == f.chosen
                      ? (f.pareto.size() == f.points.size() && f.pareto[i] ? ", chosen" : "chosen")
                      : "");
    s << line;
  }
  if (c.objective == "box_scale") {
    if (std::isnan(f.k_certified))
      s << "k*              no gains certified at any k >= " << fmt(c.box_scale_lo) << "\n";
    else if (std::isnan(f.k_failed))
      s << "k*              >= " << fmt(f.k_certified)
        << " (certified at the range's top, box_scale = " << fmt(c.box_scale_hi) << ")\n";
    else
      s << "k*              " << fmt(f.k_certified) << " (certified; not at k = " << fmt(f.k_failed) << ")\n";
  }
  return s.str();
}

} // namespace bipedmc::synthesis
