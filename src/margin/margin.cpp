#include "margin/margin.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <sstream>

#include "base/errors.hpp"
#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/worst_case_phase.hpp"
#include "campaign/worst_case_search.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/stop_signal.hpp"

namespace bipedmc::margin {

// ---------------------------------------------------------------------------------------------
// Bisection

Bracket bisect_margin(const std::function<bool(double)>& passes, double k_start, double cap, double tolerance,
                      double k_min) {
  Bracket b;
  b.cap = cap;
  const auto eval = [&](double k) {
    const bool p = passes(k);
    b.steps.push_back({k, p});
    if (p)
      b.k_pass = std::max(b.k_pass, k);
    else
      b.k_fail = std::min(b.k_fail, k);
    return p;
  };
  double k = std::min(k_start, cap);
  if (eval(k)) {
    // Expand: double until a failure or the cap passes.
    while (k < cap) {
      k = std::min(2.0 * k, cap);
      if (!eval(k)) break;
    }
    if (b.k_fail == kInf) {
      b.capped = true;
      return b;
    }
  } else {
    // Shrink: halve until a pass or below k_min.
    while (true) {
      k *= 0.5;
      if (k < k_min) {
        b.below_min = true;
        return b;
      }
      if (eval(k)) break;
    }
  }
  while (b.k_fail - b.k_pass > tolerance * b.k_fail)
    eval(0.5 * (b.k_pass + b.k_fail));
  return b;
}

Bracket bisect_bracket(const std::function<bool(double)>& passes, double k_pass, double k_fail, double cap,
                       double tolerance) {
  Bracket b;
  b.cap = cap;
  b.k_pass = k_pass;
  b.k_fail = k_fail;
  while (b.k_fail - b.k_pass > tolerance * b.k_fail) {
    const double k = 0.5 * (b.k_pass + b.k_fail);
    const bool p = passes(k);
    b.steps.push_back({k, p});
    (p ? b.k_pass : b.k_fail) = k;
  }
  return b;
}

Scan scan_margin(const std::function<bool(double)>& passes, double k_first, const std::vector<double>& grid,
                 double cap, double tolerance) {
  Scan scan;
  std::map<double, bool> seen;
  const auto eval = [&](double k) {
    if (auto it = seen.find(k); it != seen.end()) return it->second;
    const bool p = passes(k);
    seen.emplace(k, p);
    scan.steps.push_back({k, p});
    return p;
  };
  eval(std::min(k_first, cap));
  for (double k : grid)
    if (k > 0.0 && k <= cap) eval(k);
  // The scan points in increasing k (k_first among them), then each change refined.
  const std::vector<std::pair<double, bool>> points(seen.begin(), seen.end());
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    if (points[i].second == points[i + 1].second) continue;
    Change c{points[i].first, points[i + 1].first, points[i].second};
    while (c.k_hi - c.k_lo > tolerance * c.k_hi) {
      const double k = 0.5 * (c.k_lo + c.k_hi);
      (eval(k) == c.pass_below ? c.k_lo : c.k_hi) = k;
    }
    scan.changes.push_back(c);
  }
  Bracket& b = scan.margin;
  b.cap = cap;
  const auto last_pass =
      std::find_if(points.rbegin(), points.rend(), [](const std::pair<double, bool>& p) { return p.second; });
  if (last_pass == points.rend()) {
    b.below_min = true;
    b.k_fail = points.front().first;
  } else if (last_pass == points.rbegin()) {
    b.capped = true;
    b.k_pass = last_pass->first;
  } else {
    for (const Change& c : scan.changes)
      if (c.pass_below && c.k_lo >= last_pass->first) {
        b.k_pass = c.k_lo;
        b.k_fail = c.k_hi;
        break;
      }
  }
  b.steps = scan.steps;
  return scan;
}

// ---------------------------------------------------------------------------------------------
// Boxes

namespace {

std::array<Vec5*, 4> groups(RelativeErrors& e) {
  return {&e.m, &e.I, &e.l, &e.d};
}

} // namespace

double physical_cap(const UncertaintyConfig& u, double lower_cap) {
  if (u.side == BoundSide::kOneSided) return kInf;
  double emax = 0.0;
  const auto b = sampled_bounds(u);
  for (int i = 0; i < kNumSampledParams; ++i)
    emax = std::max(emax, b[static_cast<size_t>(i)]);
  return emax > 0.0 ? lower_cap / emax : kInf;
}

UncertaintyConfig scaled_parameter_box(const UncertaintyConfig& u, double k) {
  UncertaintyConfig s = u;
  for (Vec5* g : groups(s.bound))
    *g *= k;
  s.p_error_bound.setZero();
  s.p_dot_error_bound.setZero();
  return s;
}

UncertaintyConfig scaled_box(const UncertaintyConfig& u, double k) {
  UncertaintyConfig s = u;
  for (Vec5* g : groups(s.bound))
    *g *= k;
  return s;
}

bool study_has_initial_bounds(const UncertaintyConfig& u) {
  return (u.p_error_bound.array() > 0.0).any() || (u.p_dot_error_bound.array() > 0.0).any();
}

UncertaintyConfig scaled_initial_box(const UncertaintyConfig& u, const MarginConfig& c, double k) {
  UncertaintyConfig s = u;
  for (Vec5* g : groups(s.bound))
    g->setZero();
  const bool own = study_has_initial_bounds(u);
  s.p_error_bound = k * (own ? u.p_error_bound : c.p_error_unit);
  s.p_dot_error_bound = k * (own ? u.p_dot_error_bound : c.p_dot_error_unit);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Requirements at a point

double requirement_value(const Requirement& q, const SampleMetrics& m) {
  switch (q.kind) {
  case RequirementKind::kTracking: return m.at(kMaxAbsE, q.index);
  case RequirementKind::kMu: return m.at(kMuRequired);
  case RequirementKind::kNormalForce: return std::min(m.at(kMinNormalForce, 0), m.at(kMinNormalForce, 1));
  case RequirementKind::kPeakTau: return m.at(kPeakTau, q.index);
  case RequirementKind::kNuBelowOne:
    return std::max({m.at(kNuRealized, 0), m.at(kNuRealized, 1), m.at(kNuRealized, 2)});
  case RequirementKind::kAlphaMargin:
    return std::min({m.at(kAlphaMargin, 0), m.at(kAlphaMargin, 1), m.at(kAlphaMargin, 2)});
  case RequirementKind::kContactKept: return std::numeric_limits<double>::quiet_NaN();
  }
  return std::numeric_limits<double>::quiet_NaN();
}

double violation(const Requirement& q, const SampleMetrics& m) {
  // A failure breaks the requirements it belongs to (breaks_by_failure: a slip the friction one,
  // a lost contact the force and contact ones, another failure all); the others are judged on
  // the values up to the failure, as meets() does.
  if (breaks_by_failure(q, m.status)) return kInf;
  if (q.kind == RequirementKind::kContactKept) {
    const double f = std::min(m.at(kMinNormalForce, 0), m.at(kMinNormalForce, 1));
    return std::isnan(f) ? kInf : -f;
  }
  const double v = requirement_value(q, m);
  if (std::isnan(v)) return kInf;
  switch (q.kind) {
  case RequirementKind::kNormalForce: return q.limit - v;
  case RequirementKind::kNuBelowOne: return v - 1.0;
  case RequirementKind::kAlphaMargin: return 1.0 - v;
  default: return v - q.limit;
  }
}

double held_violation(const Requirement& q, const SampleMetrics& held) {
  if (is_design_failure(held.status)) return std::numeric_limits<double>::quiet_NaN();
  if (held.status != SimStatus::kOk && !is_contact_failure(held.status)) return kInf;
  SampleMetrics m = held;
  m.status = SimStatus::kOk; // the contact held: judged by the motion's values
  return violation(q, m);
}

PointCheck check_metrics(const std::vector<Requirement>& reqs, const SampleMetrics& m) {
  PointCheck c;
  c.metrics = m;
  c.metrics.at(kWallTime) = 0.0; // a measurement: kept out so that results are bit-identical
  c.met.resize(reqs.size());
  c.all_met = true;
  for (size_t r = 0; r < reqs.size(); ++r) {
    c.met[r] = meets(reqs[r], m) ? 1 : 0;
    if (!c.met[r] && c.all_met) {
      c.all_met = false;
      c.first_failed = static_cast<int>(r);
    }
  }
  return c;
}

PointCheck check_point(const CampaignStudy& study, const UncertaintyConfig& box,
                       const std::vector<Requirement>& reqs, const std::array<double, kNumSampled>& v,
                       const FactorValues& factors, const SensingStream& stream) {
  std::string message;
  const SampleMetrics m = evaluate_sample(study, box, v, factors, message, nullptr, stream);
  PointCheck c = check_metrics(reqs, m);
  c.point = v;
  c.message = message;
  return c;
}

namespace {

std::string fmt(double x, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

/// A coordinate's value in words: "m3 +92 %", "e_y_h +1.0 mm", "e_theta_3_dot -10 mrad/s".
std::string coordinate_text(int i, double v) {
  char buf[96];
  if (i < kNumSampledParams) {
    std::snprintf(buf, sizeof buf, "%s %+.0f %%", kSampledNames[static_cast<size_t>(i)], 100.0 * v);
  } else {
    const int j = i - kNumSampledParams;
    const bool angle = j % 3 == 2;
    const char* unit = j < 3 ? (angle ? "mrad" : "mm") : (angle ? "mrad/s" : "mm/s");
    std::snprintf(buf, sizeof buf, "%s %+.3g %s", kSampledNames[static_cast<size_t>(i)], 1e3 * v, unit);
  }
  return buf;
}

} // namespace

std::string largest_coordinates(const std::array<double, kNumSampled>& v,
                                const std::array<double, kNumSampled>& scale, int n) {
  // Items: a parameter group whose 5 links share one value counts once ("m +41 %"), every other
  // coordinate alone; ranked by |v| / scale.
  struct Item {
    int first;
    bool group;
  };
  static const char* kGroups[4] = {"m", "I", "l", "d"};
  std::vector<Item> items;
  for (int g = 0; g < 4; ++g) {
    const auto first = static_cast<size_t>(g * kNumLinks);
    bool same = v[first] != 0.0 && scale[first] > 0.0;
    for (int j = 1; j < kNumLinks && same; ++j)
      same = v[first + static_cast<size_t>(j)] == v[first] &&
             scale[first + static_cast<size_t>(j)] == scale[first];
    if (same) {
      items.push_back({g * kNumLinks, true});
      continue;
    }
    for (int j = 0; j < kNumLinks; ++j)
      if (scale[first + static_cast<size_t>(j)] > 0.0 && v[first + static_cast<size_t>(j)] != 0.0)
        items.push_back({g * kNumLinks + j, false});
  }
  for (int i = kNumSampledParams; i < kNumSampled; ++i)
    if (scale[static_cast<size_t>(i)] > 0.0 && v[static_cast<size_t>(i)] != 0.0) items.push_back({i, false});
  const auto key = [&](const Item& it) {
    return std::abs(v[static_cast<size_t>(it.first)]) / scale[static_cast<size_t>(it.first)];
  };
  std::stable_sort(items.begin(), items.end(), [&](const Item& a, const Item& b) { return key(a) > key(b); });
  std::string out;
  for (int k = 0; k < std::min<int>(n, static_cast<int>(items.size())); ++k) {
    const Item& it = items[static_cast<size_t>(k)];
    std::string text = coordinate_text(it.first, v[static_cast<size_t>(it.first)]);
    if (it.group)
      text = std::string(kGroups[it.first / kNumLinks]) + " (all links)" + text.substr(text.find(' '));
    out += (k == 0 ? " with " : ", ") + text;
  }
  return out;
}

std::string failure_mode(const std::vector<Requirement>& reqs, const PointCheck& c) {
  if (c.all_met) return "meets every requirement";
  const Requirement& q = reqs[static_cast<size_t>(c.first_failed)];
  const SampleMetrics& m = c.metrics;
  std::string s;
  if (breaks_by_failure(q, m.status)) {
    // The failure itself, named as what it is.
    const std::string why = c.message.empty() ? "" : ": " + c.message;
    if (m.status == SimStatus::kSlip)
      s = "a foot slips (status slip" + why + ")";
    else if (m.status == SimStatus::kContactLost)
      s = "a foot loses contact (status contact_lost" + why + ")";
    else if (is_design_failure(m.status))
      s = std::string("the design of (20)-(21) gives no controller (") + to_string(m.status) + why + ")";
    else
      s = std::string("the DSP does not complete (") + to_string(m.status) + why + ")";
  } else {
    const double v = requirement_value(q, m);
    switch (q.kind) {
    case RequirementKind::kTracking: {
      const bool angle = q.index == 2;
      s = std::string("tracking error too large: max|e_") + kCoordNames[static_cast<size_t>(q.index)] +
          "| = " + fmt(1e3 * v) + (angle ? " mrad" : " mm") + " > " + fmt(1e3 * q.limit) +
          (angle ? " mrad" : " mm");
      break;
    }
    case RequirementKind::kMu:
      s = "a foot slips: mu_required = " + fmt(v) + " > mu_available = " + fmt(q.limit);
      break;
    case RequirementKind::kNormalForce: {
      const bool front = m.at(kMinNormalForce, 1) < m.at(kMinNormalForce, 0);
      s = std::string(front ? "front" : "rear") + " foot unloads: min F_y = " + fmt(v) + " N < " +
          fmt(q.limit) + " N";
      break;
    }
    case RequirementKind::kPeakTau:
      s = std::string(kActuatorNames[static_cast<size_t>(q.index)]) +
          " torque too large: peak |tau| = " + fmt(v) + " N m > " + fmt(q.limit) + " N m";
      break;
    case RequirementKind::kNuBelowOne:
      s = "the Lyapunov condition (20) fails: nu = " + fmt(v) + " >= 1";
      break;
    case RequirementKind::kAlphaMargin: s = "alpha below (21): alpha margin = " + fmt(v) + " < 1"; break;
    case RequirementKind::kContactKept: {
      const bool front = m.at(kMinNormalForce, 1) < m.at(kMinNormalForce, 0);
      s = std::string(front ? "front" : "rear") + " foot loses contact: min F_y = " +
          fmt(std::min(m.at(kMinNormalForce, 0), m.at(kMinNormalForce, 1))) + " N <= 0";
      break;
    }
    }
  }
  std::array<double, kNumSampled> scale{};
  for (int i = 0; i < kNumSampledParams; ++i)
    scale[static_cast<size_t>(i)] = 1.0;
  // Initial errors ranked against the unit direction 1 mm, 1 mm, 1 mrad, 1 cm/s, 1 cm/s, 10 mrad/s.
  const std::array<double, 6> unit = {1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2};
  for (int j = 0; j < 6; ++j)
    scale[static_cast<size_t>(kNumSampledParams + j)] = unit[static_cast<size_t>(j)];
  return s + largest_coordinates(c.point, scale);
}

// ---------------------------------------------------------------------------------------------
// One at a time

std::string oat_item_name(int item) {
  static const char* kGroups[4] = {"m", "I", "l", "d"};
  if (item < kNumSampledParams) return kSampledNames[static_cast<size_t>(item)];
  return std::string(kGroups[item - kNumSampledParams]) + " (all links)";
}

std::array<double, kNumSampled> oat_point(int item, double e) {
  std::array<double, kNumSampled> v{};
  if (item < kNumSampledParams) {
    v[static_cast<size_t>(item)] = e;
  } else {
    const int g = item - kNumSampledParams;
    for (int j = 0; j < kNumLinks; ++j)
      v[static_cast<size_t>(g * kNumLinks + j)] = e;
  }
  return v;
}

std::vector<OatMargin>
one_at_a_time(const std::function<PointCheck(const std::array<double, kNumSampled>&)>& check,
              const std::vector<Requirement>& reqs, const UncertaintyConfig& u, const MarginConfig& c,
              int threads, const std::function<void(long)>& tick) {
  const auto bounds = sampled_bounds(u);
  std::vector<OatMargin> out(2 * kNumOatItems);
  const auto stop = [] { return g_stop_signal.load() != 0; };
  const auto body = [&](long q) {
    OatMargin& o = out[static_cast<size_t>(q)];
    o.item = static_cast<int>(q / 2);
    o.direction = q % 2 == 0 ? 1 : -1;
    double start = 0.0;
    if (o.item < kNumSampledParams) {
      start = bounds[static_cast<size_t>(o.item)];
    } else {
      for (int j = 0; j < kNumLinks; ++j)
        start = std::max(start, bounds[static_cast<size_t>((o.item - kNumSampledParams) * kNumLinks + j)]);
    }
    if (!(start > 0.0)) start = 0.1;
    o.cap = o.direction > 0 ? c.oat_max : c.lower_cap;
    o.start = std::min(start, o.cap);
    std::map<double, PointCheck> seen;
    o.bracket = bisect_margin(
        [&](double e) {
          if (stop()) throw SearchInterrupted(g_stop_signal.load());
          PointCheck pc = check(oat_point(o.item, o.direction * e));
          const bool p = pc.all_met;
          seen.emplace(e, std::move(pc));
          return p;
        },
        o.start, o.cap, c.tolerance);
    if (o.bracket.k_fail < kInf) {
      const PointCheck& f = seen.at(o.bracket.k_fail);
      o.breaks = f.first_failed;
      o.failure = failure_mode(reqs, f);
    }
  };
  parallel_for_samples(static_cast<long>(out.size()), LoopSchedule{threads, 1}, body, NeverStop{},
                       [&](long done) {
                         if (tick) tick(done);
                       });
  return out;
}

// ---------------------------------------------------------------------------------------------
// Levels

namespace {

struct Context {
  const CampaignStudy& study;
  const MarginConfig& c;
  const MarginOptions& o;
  const std::vector<Requirement>& reqs;
  long& simulations;
  const PointCheck* nominal = nullptr; ///< the nominal robot's check (k = 0 of the box axes)
};

void check_stop() {
  if (const int s = g_stop_signal.load(); s != 0) throw SearchInterrupted(s);
}

/// A deterministic level of the nominal robot alone (a box of scale 0): one simulation on the
/// sensing stream (campaign.seed, 0).
DeterministicLevel nominal_level(const Context& x, const UncertaintyConfig& box, double k) {
  check_stop();
  DeterministicLevel L;
  L.k = k;
  L.worst = check_point(x.study, box, x.reqs, {}, no_factors(), SensingStream{x.study.campaign.seed, 0});
  L.evaluations = 1;
  ++x.simulations;
  L.pass = L.worst.all_met;
  if (!L.pass) {
    L.found_by = "the nominal robot";
    L.worst_requirement = L.worst.first_failed;
    L.violators.push_back(L.worst);
  }
  return L;
}

/// The corners a deterministic level always evaluates: the 16 structured corners of the
/// parameter box, or the 2^6 vertices of the initial-state box.
std::vector<std::pair<std::string, std::array<double, kNumSampled>>>
level_corners(const UncertaintyConfig& box, bool initial_axis) {
  std::vector<std::pair<std::string, std::array<double, kNumSampled>>> out;
  if (!initial_axis) {
    for (int c = 0; c < kNumStructuredCorners; ++c)
      out.emplace_back(corner_label(c), structured_corner(box, c));
    return out;
  }
  const auto b = sampled_bounds(box);
  for (int c = 0; c < 64; ++c) {
    std::array<double, kNumSampled> v{};
    std::string label;
    for (int j = 0; j < 6; ++j) {
      const bool up = (c >> j) & 1;
      v[static_cast<size_t>(kNumSampledParams + j)] =
          (up ? 1.0 : -1.0) * b[static_cast<size_t>(kNumSampledParams + j)];
      label += up ? '+' : '-';
    }
    out.emplace_back(label, v);
  }
  return out;
}

DeterministicLevel deterministic_level(const Context& x, const UncertaintyConfig& box, bool initial_axis,
                                       double k) {
  DeterministicLevel L;
  L.k = k;
  // The level's study is the study with the box at k: the campaign's search (corners, then
  // DIRECT-L and BOBYQA per requirement, ranked by the values with the contact held) runs on it
  // as it runs on a campaign's box (one worst-case search: src/margin/README.md).
  CampaignStudy level = x.study;
  level.uncertainty = box;
  const Sampler sampler(level.campaign.design, box, 1, level.campaign.seed); // the box's bounds
  const auto corners = level_corners(box, initial_axis);
  const int R = static_cast<int>(x.reqs.size());
  const long total = static_cast<long>(corners.size()) + static_cast<long>(R) * x.c.evaluations;
  Progress progress(total, x.o.progress, stderr, "simulations");
  std::vector<PointEvaluation> ce(corners.size());
  std::vector<PointCheck> cc(corners.size());
  parallel_for_samples(
      static_cast<long>(corners.size()), LoopSchedule{x.o.threads, 1},
      [&](long i) {
        const size_t c = static_cast<size_t>(i);
        ce[c] = evaluate_point(level, corners[c].second);
        cc[c] = check_metrics(x.reqs, ce[c].metrics);
        cc[c].point = corners[c].second;
        cc[c].message = ce[c].message;
      },
      [] { return g_stop_signal.load() != 0; }, [&](long done) { progress.update(done, 0); });
  check_stop();
  L.evaluations = static_cast<int>(corners.size());
  // Per requirement: the corner of its largest held violation, where its search starts.
  struct Run {
    size_t start = 0;
    double start_value = -kInf;
    SearchResult search;
    bool failed = false; ///< a point of the search fails a requirement (as the robot runs)
    PointCheck failure;  ///< the first such point
  };
  std::vector<Run> runs(static_cast<size_t>(R));
  for (int r = 0; r < R; ++r) {
    Run& run = runs[static_cast<size_t>(r)];
    for (size_t i = 0; i < ce.size(); ++i) {
      const double v = held_violation(x.reqs[static_cast<size_t>(r)], ce[i].held);
      if (v > run.start_value) run.start_value = v, run.start = i;
    }
  }
  if (x.c.evaluations > 0) {
    std::atomic<long> spent{0};
    parallel_for_samples(
        R, LoopSchedule{x.o.threads, 1},
        [&](long r) {
          const Requirement& q = x.reqs[static_cast<size_t>(r)];
          Run& run = runs[static_cast<size_t>(r)];
          const PointObserver seen = [&](const std::array<double, kNumSampled>& v, const PointEvaluation& e) {
            ++spent;
            if (run.failed) return;
            PointCheck pc = check_metrics(x.reqs, e.metrics);
            if (pc.all_met) return;
            run.failed = true;
            pc.point = v;
            pc.message = e.message;
            run.failure = std::move(pc);
          };
          run.search = nlopt_worst_case_search(
              level, sampler, -1, corners[run.start].second, run.start_value,
              [&q](const SampleMetrics& held) { return held_violation(q, held); }, x.c.evaluations,
              [] { return g_stop_signal.load() != 0; }, true,
              initial_axis ? SearchSpace::kInitialState : SearchSpace::kParameters, seen);
        },
        [] { return g_stop_signal.load() != 0; },
        [&](long) { progress.update(static_cast<long>(corners.size()) + spent.load(), 0); });
    check_stop();
  }
  for (const Run& run : runs)
    L.evaluations += run.search.evaluations;
  // The level's worst point: the first requirement (list order) violated at its worst, held, by
  // a corner or by its search, at the point of its largest violation; failing for another reason
  // (a design failure, which no search ranks), the first corner that fails, then the first point
  // of a search that failed.
  for (int r = 0; r < R && L.pass; ++r) {
    const Run& run = runs[static_cast<size_t>(r)];
    const bool searched = run.search.moved && run.search.best_value > run.start_value;
    const double worst = searched ? run.search.best_value : run.start_value;
    if (!(worst > 0.0)) continue;
    L.pass = false;
    L.worst_violation = worst;
    if (searched) {
      L.found_by = "search of " + x.reqs[static_cast<size_t>(r)].name;
      L.worst = check_metrics(x.reqs, run.search.best_metrics);
      L.worst.point = run.search.best;
      L.worst.message = run.search.best_message;
    } else {
      L.found_by = "corner " + corners[run.start].first;
      L.worst = cc[run.start];
    }
  }
  for (size_t i = 0; i < cc.size() && L.pass; ++i) {
    if (cc[i].all_met) continue;
    L.pass = false;
    L.found_by = "corner " + corners[i].first;
    L.worst = cc[i];
  }
  for (int r = 0; r < R && L.pass; ++r) {
    const Run& run = runs[static_cast<size_t>(r)];
    if (!run.failed) continue;
    L.pass = false;
    L.found_by = "search of " + x.reqs[static_cast<size_t>(r)].name;
    L.worst = run.failure;
  }
  if (!L.pass) L.worst_requirement = L.worst.first_failed;
  // Every violating point, once (the cuts of robust synthesis).
  const auto add_violator = [&L](const PointCheck& pc) {
    for (const PointCheck& v : L.violators)
      if (v.point == pc.point) return;
    L.violators.push_back(pc);
  };
  for (size_t i = 0; i < cc.size(); ++i) {
    bool held_violated = false;
    for (const Requirement& q : x.reqs)
      held_violated = held_violated || held_violation(q, ce[i].held) > 0.0;
    if (!cc[i].all_met || held_violated) add_violator(cc[i]);
  }
  for (int r = 0; r < R; ++r) {
    const Run& run = runs[static_cast<size_t>(r)];
    if (run.search.moved && run.search.best_value > 0.0) {
      PointCheck pc = check_metrics(x.reqs, run.search.best_metrics);
      pc.point = run.search.best;
      pc.message = run.search.best_message;
      add_violator(pc);
    }
    if (run.failed) add_violator(run.failure);
  }
  x.simulations += L.evaluations;
  progress.finish(L.evaluations, L.pass ? 0 : 1);
  return L;
}

ProbabilisticLevel probabilistic_level(const Context& x, const UncertaintyConfig& box, double k) {
  ProbabilisticLevel L;
  L.k = k;
  const long n = x.c.samples;
  const Sampler sampler(x.study.campaign.design, box, n, x.o.seed);
  std::vector<PointCheck> rows(static_cast<size_t>(n));
  Progress progress(n, x.o.progress, stderr, "samples");
  std::atomic<long> failed{0};
  const long ran = parallel_for_samples(
      n, LoopSchedule{x.o.threads, 1},
      [&](long i) {
        // Campaign sample i of the box at k: its values, its implementation factors and its
        // sensing-noise stream (seed, i), as `bipedmc campaign` of that box with this seed.
        rows[static_cast<size_t>(i)] =
            check_point(x.study, box, x.reqs, sampler.sample(i), sampler.factor_values(i),
                        SensingStream{sampler.seed(), static_cast<std::uint64_t>(i)});
        if (!rows[static_cast<size_t>(i)].all_met) ++failed;
      },
      [] { return g_stop_signal.load() != 0; }, [&](long done) { progress.update(done, failed.load()); });
  check_stop();
  progress.finish(ran, failed.load());
  x.simulations += n;
  L.met.assign(x.reqs.size(), 0);
  long all = 0;
  for (const PointCheck& p : rows) {
    ++L.status[static_cast<size_t>(p.metrics.status)];
    for (size_t r = 0; r < x.reqs.size(); ++r)
      L.met[r] += p.met[r];
    all += p.all_met;
  }
  L.verdict = decide_yield(all, n, x.study.requirements.yield, x.study.requirements.confidence);
  return L;
}

/// One axis: what k means and what a level at k evaluates.
struct AxisSpec {
  std::string axis; ///< stored name
  const char* label;
  std::function<UncertaintyConfig(double)> box_at;
  std::function<void(CampaignStudy&, double)> apply; ///< the study at k (empty: the study itself)
  /// The study in the limit k -> 0 (continuous-time law, no delay), checked first (empty: none).
  std::function<void(CampaignStudy&)> limit;
  bool initial_corners = false; ///< the 2^6 initial-state vertices as corners
  double unit = 1.0;
  double cap = kInf;
  std::string cap_reason;
  double k_start = 1.0;
  double k_min = 1.0 / 1024.0;
  /// Scan k_start and k = 4^j k_min up to the cap before bisecting (scan_margin), for an axis
  /// whose answer need not be monotone in k; else bisect_margin from k_start.
  bool scan = false;
  /// Each deterministic level is one simulation of the nominal robot (a box of scale 0: the
  /// corners and the search would repeat that one point).
  bool nominal_only = false;
};

void margin_axis(const Context& x, AxisMargin& a, const AxisSpec& spec) {
  a.axis = spec.axis;
  a.unit = spec.unit;
  a.unit_box = spec.box_at(1.0);
  a.cap = spec.cap;
  a.cap_reason = spec.cap_reason;
  // The study of level k: the implementation axes change the controller's rate or delay.
  const auto with_study = [&](double k, const auto& body) {
    if (!spec.apply) return body(x);
    CampaignStudy s = x.study;
    spec.apply(s, k);
    const Context y{s, x.c, x.o, x.reqs, x.simulations};
    return body(y);
  };
  const char* name = spec.label;
  // A box axis whose nominal robot (k = 0) already fails: no scale of the box passes, and no
  // bisection runs (it would halve k down to k_min with a search at every level for nothing).
  if (!spec.limit && !spec.apply && x.nominal != nullptr && !x.nominal->all_met) {
    if (x.o.progress) std::fprintf(stderr, "margin: %s: the nominal robot fails, no scale passes\n", name);
    a.limit_fails = true;
    DeterministicLevel L;
    L.k = 0.0;
    L.pass = false;
    L.evaluations = 0;
    L.found_by = "the nominal robot (k = 0)";
    L.worst = *x.nominal;
    L.worst_requirement = x.nominal->first_failed;
    a.det.k_pass = 0.0;
    a.det.k_fail = 0.0;
    a.det.cap = a.cap;
    a.det.below_min = true;
    a.det_fail = L;
    if (x.o.deterministic) a.det_levels.push_back(std::move(L));
    if (x.o.probabilistic && x.study.requirements.yield > 0.0) {
      a.has_prob = true;
      for (Bracket* b : {&a.prob_pass, &a.prob_not_fail}) {
        b->k_pass = 0.0;
        b->k_fail = 0.0;
        b->cap = a.cap;
        b->below_min = true;
      }
    }
    return;
  }
  if (x.o.deterministic && spec.limit) {
    // If the box fails at its worst case even in the limit, no rate (delay) passes: say so
    // instead of halving k down to k_min with a full search at every level.
    if (x.o.progress) std::fprintf(stderr, "margin: %s, deterministic, limit k -> 0\n", name);
    CampaignStudy s = x.study;
    spec.limit(s);
    const Context y{s, x.c, x.o, x.reqs, x.simulations};
    DeterministicLevel L = spec.nominal_only
                               ? nominal_level(y, spec.box_at(1.0), 0.0)
                               : deterministic_level(y, spec.box_at(1.0), spec.initial_corners, 0.0);
    if (!L.pass) {
      a.limit_fails = true;
      a.det.k_pass = 0.0;
      a.det.k_fail = 0.0;
      a.det.cap = a.cap;
      a.det.below_min = true;
      a.det_fail = L;
      a.det_levels.push_back(std::move(L));
    }
  }
  if (x.o.deterministic && !a.limit_fails) {
    const auto level_passes = [&](double k) {
      if (x.o.progress) std::fprintf(stderr, "margin: %s, deterministic, k = %s\n", name, fmt(k, 5).c_str());
      DeterministicLevel L = with_study(k, [&](const Context& y) {
        return spec.nominal_only ? nominal_level(y, spec.box_at(k), k)
                                 : deterministic_level(y, spec.box_at(k), spec.initial_corners, k);
      });
      const bool p = L.pass;
      a.det_levels.push_back(std::move(L));
      return p;
    };
    if (spec.scan) {
      std::vector<double> grid;
      for (double k = spec.k_min; k < a.cap; k *= 4.0)
        grid.push_back(k);
      grid.push_back(a.cap);
      const Scan scan = scan_margin(level_passes, spec.k_start, grid, a.cap, x.c.tolerance);
      a.det = scan.margin;
      a.det_changes = scan.changes;
      for (const Change& c : scan.changes)
        a.faster_fails = a.faster_fails || !c.pass_below;
    } else {
      a.det = bisect_margin(level_passes, spec.k_start, a.cap, x.c.tolerance, spec.k_min);
    }
    for (const DeterministicLevel& L : a.det_levels)
      if (!L.pass && L.k == a.det.k_fail) a.det_fail = L;
  }
  if (x.o.probabilistic && x.study.requirements.yield > 0.0) {
    a.has_prob = true;
    std::map<double, ProbabilisticLevel> levels;
    const auto level = [&](double k) -> const ProbabilisticLevel& {
      auto it = levels.find(k);
      if (it == levels.end()) {
        if (x.o.progress)
          std::fprintf(stderr, "margin: %s, probabilistic, k = %s\n", name, fmt(k, 5).c_str());
        it = levels
                 .emplace(k,
                          with_study(
                              k, [&](const Context& y) { return probabilistic_level(y, spec.box_at(k), k); }))
                 .first;
      }
      return it->second;
    };
    a.prob_pass = bisect_margin([&](double k) { return level(k).verdict.verdict == Verdict::kPass; },
                                spec.k_start, a.cap, x.c.tolerance, spec.k_min);
    // The second bisection starts from what the first one knows: the largest level that did not
    // fail and the smallest failing level above it (no new level where the answer is known).
    const auto not_fail = [&](double k) { return level(k).verdict.verdict != Verdict::kFail; };
    double lo = 0.0, hi = kInf;
    for (const auto& [k, L] : levels)
      if (L.verdict.verdict != Verdict::kFail) lo = std::max(lo, k);
    for (const auto& [k, L] : levels)
      if (L.verdict.verdict == Verdict::kFail && k > lo) hi = std::min(hi, k);
    if (lo > 0.0 && hi < kInf)
      a.prob_not_fail = bisect_bracket(not_fail, lo, hi, a.cap, x.c.tolerance);
    else
      a.prob_not_fail =
          bisect_margin(not_fail, lo > 0.0 ? lo : spec.k_start, a.cap, x.c.tolerance, spec.k_min);
    for (auto& [k, L] : levels)
      a.prob_levels.push_back(L);
  }
}

AxisSpec box_axis_spec(const Context& x, bool initial_axis) {
  AxisSpec spec;
  spec.axis = initial_axis ? "initial_state" : "parameters";
  spec.label = initial_axis ? "initial state" : "parameters";
  spec.box_at = [&x, initial_axis](double k) {
    return initial_axis ? scaled_initial_box(x.study.uncertainty, x.c, k)
                        : scaled_parameter_box(x.study.uncertainty, k);
  };
  spec.initial_corners = initial_axis;
  const double phys = initial_axis ? kInf : physical_cap(x.study.uncertainty, x.c.lower_cap);
  spec.cap = std::min(x.c.k_max, phys);
  spec.cap_reason = phys < x.c.k_max ? "a lower bound -k E reaches -" + fmt(x.c.lower_cap) +
                                           " (a relative error <= -1 is unphysical)"
                                     : "k_max of [margin]";
  return spec;
}

/// The implementation axes keep the study's own box (k = 1) and move the controller: the
/// control period h = k h_1 (rate f_1 / k), or the delay = k periods at the study's rate.  The
/// margin asks how slow or late the controller may be before a requirement breaks; the
/// continuous-time law is the limit k -> 0 of the first axis, no delay that of the second.
AxisSpec implementation_axis_spec(const Context& x, bool delay_axis) {
  AxisSpec spec;
  spec.box_at = [&x](double) { return x.study.uncertainty; };
  spec.k_min = 1.0 / 64.0;
  if (!delay_axis) {
    const double f1 = control_rate_of_unit(x.study, x.c);
    spec.axis = "control_period";
    spec.label = "control period";
    spec.unit = 1.0 / f1;
    spec.apply = [f1](CampaignStudy& s, double k) { s.implementation.control_rate = f1 / k; };
    spec.limit = [](CampaignStudy& s) {
      s.implementation.control_rate = 0.0; // the continuous-time law: no delay, lag or rate limit
      s.implementation.delay = 0.0;
      s.implementation.actuator_lag = 0.0;
      s.implementation.rate_limit = 0.0;
    };
    spec.scan = true; // not monotone: differenced encoders (src/margin/README.md)
    spec.cap = control_period_cap(x.study, x.c);
    spec.cap_reason =
        spec.cap < x.c.k_max ? "a control period longer than reference.duration" : "k_max of [margin]";
  } else {
    spec.axis = "delay";
    spec.label = "delay";
    spec.unit = 1.0;
    spec.apply = [](CampaignStudy& s, double k) { s.implementation.delay = k; };
    spec.limit = [](CampaignStudy& s) { s.implementation.delay = 0.0; };
    spec.cap = 10.0;
    spec.cap_reason = "implementation.delay <= 10 periods";
    if (x.study.implementation.delay > 0.0) spec.k_start = x.study.implementation.delay;
  }
  return spec;
}

/// Why a faster control rate can fail where a slower one passes, from the study's sensing.
std::string faster_rate_reason(const ImplementationConfig& im) {
  if (im.velocity == SensedVelocity::kDifference && (im.encoder_resolution().array() > 0.0).any())
    return "the controller differences quantized angles: its velocity error is up to q f_c (q = 2 pi / "
           "counts), so it grows with the rate f_c";
  if (im.velocity == SensedVelocity::kDifference && (im.noise_theta.array() > 0.0).any())
    return "the controller differences noisy angles: the noise of its velocity is sqrt(2) sd f_c, so it "
           "grows with the rate f_c";
  return "not the sensing (no differenced encoders or noise): the held torque's phase against the motion, "
         "e.g. a control instant that lands on the worst moment of the reference";
}

/// The control-period axis at the study's box, then the same axis (deterministic) for the
/// nominal robot and, when the study's box has no minimum rate, at the parameter axis's
/// k*_det (its worst case holds at the study's own rate or in continuous time).
void control_rate_axis(const Context& x, MarginResult& r) {
  margin_axis(x, r.control_period, implementation_axis_spec(x, false));
  AxisMargin& a = r.control_period;
  if (a.faster_fails) a.faster_fails_reason = faster_rate_reason(x.study.implementation);
  if (!x.o.deterministic) return;
  std::vector<double> scales;
  const bool no_rate = a.limit_fails || a.det.below_min;
  const double k_box = r.parameters.det.k_pass;
  if (no_rate && !r.parameters.det_levels.empty() && k_box > 0.0 && k_box < 1.0) scales.push_back(k_box);
  scales.push_back(0.0);
  MarginOptions det_only = x.o;
  det_only.probabilistic = false;
  for (double scale : scales) {
    CampaignStudy smaller = x.study;
    smaller.uncertainty = scaled_parameter_box(x.study.uncertainty, scale);
    const Context y{smaller, x.c, det_only, x.reqs, x.simulations, nullptr};
    AxisSpec spec = implementation_axis_spec(y, false);
    spec.nominal_only = scale == 0.0;
    spec.label = scale == 0.0 ? "control period, nominal robot" : "control period, box at k*_det";
    AxisMargin sub;
    sub.box_scale = scale;
    margin_axis(y, sub, spec);
    if (sub.faster_fails) sub.faster_fails_reason = faster_rate_reason(x.study.implementation);
    a.smaller_boxes.push_back(std::move(sub));
  }
}

} // namespace

double control_rate_of_unit(const CampaignStudy& study, const MarginConfig& c) {
  return study.implementation.sampled() ? study.implementation.control_rate : c.control_rate_unit;
}

double control_period_cap(const CampaignStudy& study, const MarginConfig& c) {
  return std::min(c.k_max, study.reference.duration * control_rate_of_unit(study, c));
}

bool fails_own_implementation(const CampaignStudy& study, const MarginResult& r) {
  // The rate axis need not be monotone: the study's own rate fails when its level (k = 1, always
  // scanned) fails, whatever a slower rate does.
  bool own_rate_fails = false;
  for (const DeterministicLevel& L : r.control_period.det_levels)
    if (L.k == 1.0 && !L.pass) own_rate_fails = true;
  const bool rate = study.implementation.sampled() && !r.control_period.det_levels.empty() &&
                    (r.control_period.det.k_pass < 1.0 || own_rate_fails);
  const bool delay = !r.delay.det_levels.empty() && r.delay.det.k_pass < study.implementation.delay;
  return rate || delay;
}

MarginResult run_margins(const CampaignStudy& study, const MarginConfig& c, const MarginOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  MarginResult r;
  r.requirements = requirement_list(study.requirements, study.controller);
  if (r.requirements.empty())
    throw RefusalError("margin: " + study.source_path +
                       " has no [requirements]: a margin is the distance to a requirement (add the section, "
                       "src/requirements/README.md)");
  if (o.delay && !study.implementation.sampled())
    throw RefusalError("margin: the delay axis of " + study.source_path +
                       " needs implementation.control_rate > 0 (a delay is counted in control periods)");
  r.threads = o.threads;
  r.seed = o.seed;
  r.samples = c.samples;
  r.initial_from_study = study_has_initial_bounds(study.uncertainty);
  // The sensing stream (campaign.seed, 0) of every point that is no sample (evaluate_point).
  r.nominal = check_point(study, scaled_parameter_box(study.uncertainty, 0.0), r.requirements, {},
                          no_factors(), SensingStream{study.campaign.seed, 0});
  ++r.simulations;
  Context x{study, c, o, r.requirements, r.simulations, &r.nominal};
  if (o.progress)
    std::fprintf(stderr, "margin: nominal plant %s\n", failure_mode(r.requirements, r.nominal).c_str());
  if (o.parameters) margin_axis(x, r.parameters, box_axis_spec(x, false));
  if (o.oat) {
    if (o.progress) std::fprintf(stderr, "margin: one-at-a-time, %d bisections\n", 2 * kNumOatItems);
    Progress progress(2 * kNumOatItems, o.progress, stderr, "bisections");
    const UncertaintyConfig nominal_box = scaled_parameter_box(study.uncertainty, 0.0);
    std::atomic<long> sims{0};
    r.oat = one_at_a_time(
        [&](const std::array<double, kNumSampled>& v) {
          ++sims;
          return check_point(study, nominal_box, r.requirements, v, no_factors(),
                             SensingStream{study.campaign.seed, 0});
        },
        r.requirements, study.uncertainty, c, o.threads, [&](long done) { progress.update(done, 0); });
    progress.finish(2 * kNumOatItems, 0);
    r.simulations += sims.load();
  }
  if (o.initial) margin_axis(x, r.initial, box_axis_spec(x, true));
  if (o.control_rate) control_rate_axis(x, r);
  if (o.delay) margin_axis(x, r.delay, implementation_axis_spec(x, true));
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

DeterministicLevel deterministic_level(const CampaignStudy& study, const MarginConfig& c,
                                       const MarginOptions& o, const UncertaintyConfig& box,
                                       bool initial_axis, double k) {
  const std::vector<Requirement> reqs = requirement_list(study.requirements, study.controller);
  long simulations = 0;
  const Context x{study, c, o, reqs, simulations, nullptr};
  return deterministic_level(x, box, initial_axis, k);
}

} // namespace bipedmc::margin
