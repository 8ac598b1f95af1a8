#include "synthesis/joint_adversary.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "campaign/sample_evaluation.hpp"
#include "campaign/worst_case_phase.hpp"
#include "campaign/worst_case_search.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/stop_signal.hpp"
#include "synthesis/robust_synthesis.hpp"
#include "uq/sampling.hpp"

namespace bipedmc::synthesis {

namespace {

std::string fmt(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

bool same_point(const Point& a, const Point& b) {
  return a.values == b.values && a.stream == b.stream &&
         std::memcmp(a.factors.data(), b.factors.data(), sizeof(double) * a.factors.size()) == 0;
}

/// " (control_rate 712 Hz, delay 0.4 periods)": the factors of a point that differ from the study's.
std::string factor_text(const Point& p) {
  std::string s;
  for (int f = 0; f < kNumFactors; ++f) {
    const double v = p.factors[static_cast<size_t>(f)];
    if (std::isnan(v)) continue;
    s += (s.empty() ? "" : ", ") + std::string(kFactorInfo[static_cast<size_t>(f)].name) + " " + fmt(v) +
         " " + kFactorInfo[static_cast<size_t>(f)].unit;
  }
  return s.empty() ? s : " (" + s + ")";
}

} // namespace

std::vector<JointCoordinate> joint_coordinates(const UncertaintyConfig& box) {
  std::vector<JointCoordinate> c;
  const std::array<double, kNumSampled> b = sampled_bounds(box);
  for (int i = 0; i < kNumSampled; ++i) {
    const double e = b[static_cast<size_t>(i)];
    if (!(e > 0.0)) continue;
    const bool parameter = i < kNumSampledParams;
    c.push_back(JointCoordinate{i, parameter && box.side == BoundSide::kOneSided ? 0.0 : -e, e});
  }
  for (int f = 0; f < kNumFactors; ++f)
    if (box.factors.range[static_cast<size_t>(f)].varied())
      c.push_back(JointCoordinate{kNumSampled + f, 0.0, 1.0});
  return c;
}

bool joint_search_applies(const UncertaintyConfig& box) {
  const std::array<double, kNumSampled> b = sampled_bounds(box);
  bool parameters = false, initial = false;
  for (int i = 0; i < kNumSampled; ++i)
    (i < kNumSampledParams ? parameters : initial) |= b[static_cast<size_t>(i)] > 0.0;
  return box.factors.any() || (parameters && initial);
}

Point joint_point(const UncertaintyConfig& box, const std::vector<JointCoordinate>& coordinates,
                  const std::vector<double>& x) {
  Point p = Point::free({});
  for (size_t k = 0; k < coordinates.size(); ++k) {
    const JointCoordinate& c = coordinates[k];
    const double v = std::min(c.hi, std::max(c.lo, x[k]));
    if (c.index < kNumSampled)
      p.values[static_cast<size_t>(c.index)] = v;
    else
      p.factors[static_cast<size_t>(c.index - kNumSampled)] = box.factors.value(c.index - kNumSampled, v);
  }
  return p;
}

JointSearch joint_search(const CampaignStudy& sy, const std::vector<Requirement>& reqs,
                         const std::vector<double>& scales, const std::array<double, kNumSampled>& start,
                         int budget, int threads) {
  const std::vector<JointCoordinate> coords = joint_coordinates(sy.uncertainty);
  std::vector<double> lo, hi, x0;
  for (const JointCoordinate& c : coords) {
    lo.push_back(c.lo), hi.push_back(c.hi);
    x0.push_back(c.index < kNumSampled ? std::min(c.hi, std::max(c.lo, start[static_cast<size_t>(c.index)]))
                                       : 0.5);
  }
  const auto R = static_cast<long>(reqs.size());
  struct Run {
    double best = -kViolationCap;
    Point best_point, first_violator;
    bool violated = false;
    int evaluations = 0;
  };
  std::vector<Run> runs(static_cast<size_t>(R));
  parallel_for_samples(
      R, LoopSchedule{threads, 1},
      [&](long r) {
        Run& run = runs[static_cast<size_t>(r)];
        const auto f = [&](const std::vector<double>& x) {
          const Point p = joint_point(sy.uncertainty, coords, x);
          const PointEvaluation e = evaluate_point(sy, p);
          const double g = scenario_constraints(reqs, scales, e.held)[static_cast<size_t>(r)];
          if (g > 0.0 && !run.violated) run.violated = true, run.first_violator = p;
          return g;
        };
        double best = -std::numeric_limits<double>::infinity(); // x0's value: not known
        const std::vector<double> x =
            nlopt_maximise(f, lo, hi, x0, budget, best, run.evaluations, [] { return stop_requested(); });
        run.best = best;
        run.best_point = joint_point(sy.uncertainty, coords, x);
      },
      [] { return stop_requested(); });
  if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
  JointSearch out;
  for (long r = 0; r < R; ++r) {
    const Run& run = runs[static_cast<size_t>(r)];
    out.worst.push_back(run.best);
    out.evaluations += run.evaluations;
    if (!run.violated) continue;
    const std::string name = reqs[static_cast<size_t>(r)].name;
    for (const Point* p : {&run.best_point, &run.first_violator}) {
      bool known = false;
      for (const Point& q : out.violators)
        known = known || same_point(q, *p);
      if (known) continue;
      out.violators.push_back(*p);
      out.where.push_back("joint search of " + name + ": " +
                          (p == &run.best_point ? "its worst, " : "its first, ") + fmt(run.best) +
                          " limits at its worst" + factor_text(*p));
    }
  }
  return out;
}

} // namespace bipedmc::synthesis
