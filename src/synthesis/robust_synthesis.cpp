#include "synthesis/robust_synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>

#include "campaign/campaign_runner.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/worst_case_phase.hpp"
#include "campaign/worst_case_search.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"
#include "synthesis/joint_adversary.hpp"

namespace bipedmc::synthesis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The objective of a scenario that has no value (a design failure): worse than any value.
constexpr double kObjectivePenalty = 1e3;

/// Whether the sensors add random noise (the stream matters): noise_theta or noise_theta_dot.
bool has_random_noise(const ImplementationConfig& c) {
  return (c.noise_theta.array() > 0.0).any() || (c.noise_theta_dot.array() > 0.0).any();
}

double clamp_penalty(double v) {
  if (std::isnan(v) || v == std::numeric_limits<double>::infinity()) return kPenalty;
  return std::clamp(v, -kViolationCap, kViolationCap);
}

/// The objective's value on one scenario (metrics with the contact held).
double scenario_objective(const std::string& objective, const CampaignStudy& sy, const SampleMetrics& held) {
  double v = kNaN;
  if (objective == "tracking_ratio") {
    v = tracking_ratio(sy, held);
  } else if (objective == "mu_required") {
    v = held.at(kMuRequired);
  } else if (objective == "peak_tau") {
    for (int j = 0; j < kNumActuators; ++j)
      v = std::isnan(v) ? held.at(kPeakTau, j) : std::max(v, held.at(kPeakTau, j));
  }
  if (!std::isfinite(v) || is_design_failure(held.status)) return kObjectivePenalty;
  return std::min(v, kObjectivePenalty);
}

std::string fmt(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

class BipedProblem final : public SemiInfiniteProblem {
public:
  BipedProblem(const CampaignStudy& study, const SynthesisConfig& c, const MarginConfig& mc,
               const SynthesisOptions& o, SynthesisResult& r)
      : study_(study), c_(c), mc_(mc), o_(o), r_(r) {}

  int dimension() const override { return static_cast<int>(r_.variables.size()); }
  int num_constraints() const override { return static_cast<int>(r_.requirements.size()); }
  std::vector<double> lower() const override {
    std::vector<double> v;
    for (const GainVariable& g : r_.variables)
      v.push_back(g.log_lo);
    return v;
  }
  std::vector<double> upper() const override {
    std::vector<double> v;
    for (const GainVariable& g : r_.variables)
      v.push_back(g.log_hi);
    return v;
  }
  long scenarios() const override { return static_cast<long>(r_.scenarios.size()); }

  Evaluation evaluate(const std::vector<double>& y) override {
    const CampaignStudy sy = apply_variables(study_, r_.variables, y);
    CampaignStudy tuning = sy; // the noise streams of the common-random-number samples
    tuning.campaign.seed = c_.seed;
    const std::vector<Requirement> reqs = requirement_list(sy.requirements, sy.controller);
    const auto& S = r_.scenarios;
    std::vector<PointEvaluation> e(S.size());
    parallel_for_samples(
        static_cast<long>(S.size()), LoopSchedule{o_.threads, 1},
        [&](long i) {
          const Scenario& s = S[static_cast<size_t>(i)];
          e[static_cast<size_t>(i)] = evaluate_point(s.noise_seed == sy.campaign.seed ? sy : tuning, s.point);
        },
        [] { return stop_requested(); });
    r_.simulations += static_cast<long>(S.size());
    Evaluation out;
    out.constraints.reserve(reqs.size() * S.size());
    // "box_scale" maximises k over runs of "change" (box_scale_front.hpp): within one run, "change".
    const bool change = c_.objective == "change" || c_.objective == "box_scale";
    out.objective = change ? gain_change(y) : -kObjectivePenalty;
    for (const PointEvaluation& pe : e) {
      const std::vector<double> g = scenario_constraints(reqs, r_.scales, pe.held);
      out.constraints.insert(out.constraints.end(), g.begin(), g.end());
      if (!change) out.objective = std::max(out.objective, scenario_objective(c_.objective, sy, pe.held));
    }
    return out;
  }

  AdversaryOutcome adversary(const std::vector<double>& y) override {
    const int iteration = static_cast<int>(r_.oa.iterations.size());
    const CampaignStudy sy = apply_variables(study_, r_.variables, y);
    const std::vector<Requirement> reqs = requirement_list(sy.requirements, sy.controller);
    margin::MarginOptions mo;
    mo.threads = o_.threads;
    mo.progress = false;
    MarginConfig mc = mc_;
    if (c_.adversary_evaluations > 0) mc.evaluations = c_.adversary_evaluations;
    AdversaryOutcome out;
    out.worst.assign(reqs.size(), -kViolationCap);
    // The parameter box (the campaign's search: corners, DIRECT-L, BOBYQA per requirement),
    // then, when the study bounds the initial state, its 2^6 vertices and its search at the
    // nominal plant (the margin's initial-state axis at k = 1).
    std::vector<std::pair<margin::DeterministicLevel, std::string>> levels;
    levels.emplace_back(margin::deterministic_level(sy, mc, mo, study_.uncertainty, false, 1.0),
                        "parameters");
    if (margin::study_has_initial_bounds(study_.uncertainty))
      levels.emplace_back(margin::deterministic_level(
                              sy, mc, mo, margin::scaled_initial_box(study_.uncertainty, mc, 1.0), true, 1.0),
                          "initial state");
    std::vector<Point> found;
    std::vector<std::string> where;
    for (const auto& [L, axis] : levels) {
      out.evaluations += L.evaluations;
      for (const margin::PointCheck& pc : L.violators) {
        found.push_back(Point::free(pc.point));
        where.push_back(axis + " " + (L.found_by.empty() ? "search" : L.found_by) + ": " +
                        margin::failure_mode(reqs, pc));
      }
      if (!L.pass && out.found_by.empty())
        out.found_by = axis + ", " + L.found_by + ": " + margin::failure_mode(reqs, L.worst);
    }
    // Then, when the box has implementation factors or both parameter and initial-state bounds,
    // the joint search of all of them at once (joint_adversary.hpp).
    if (c_.joint_search && joint_search_applies(study_.uncertainty)) {
      const JointSearch J =
          joint_search(sy, reqs, r_.scales, levels.front().first.worst.point, mc.evaluations, o_.threads);
      out.evaluations += J.evaluations;
      found.insert(found.end(), J.violators.begin(), J.violators.end());
      where.insert(where.end(), J.where.begin(), J.where.end());
      if (out.found_by.empty() && !J.where.empty()) out.found_by = J.where.front();
    }
    r_.simulations += out.evaluations;
    // The sensing noise: a stream is not a coordinate of the box, so the adversary samples it.
    // At the parameter search's worst point and at each joint violator, adversary_noise_streams
    // fresh streams of synthesis.seed (after the M samples' streams, new ones each iteration;
    // never campaign.seed's, the verification's); the worst stream of a point that violates is
    // added with its stream.
    if (c_.adversary_noise_streams > 0 && has_random_noise(sy.implementation)) {
      CampaignStudy tuning = sy;
      tuning.campaign.seed = c_.seed;
      std::vector<Point> bases = {Point::free(levels.front().first.worst.point)};
      std::vector<std::string> base_where = {"the parameter search's worst point"};
      for (size_t i = 0; i < found.size(); ++i)
        if (where[i].rfind("joint search of ", 0) == 0)
          bases.push_back(found[i]), base_where.push_back(where[i]);
      const auto N = static_cast<long>(c_.adversary_noise_streams);
      const long total = static_cast<long>(bases.size()) * N;
      std::vector<std::vector<double>> g(static_cast<size_t>(total));
      const auto stream_of = [&](long s) {
        return static_cast<std::uint64_t>(c_.samples + static_cast<long>(iteration) * N + s);
      };
      parallel_for_samples(
          total, LoopSchedule{o_.threads, 1},
          [&](long t) {
            Point p = bases[static_cast<size_t>(t / N)];
            p.stream = stream_of(t % N);
            g[static_cast<size_t>(t)] = scenario_constraints(reqs, r_.scales, evaluate_point(tuning, p).held);
          },
          [] { return stop_requested(); });
      if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
      out.evaluations += total;
      r_.simulations += total;
      for (size_t b = 0; b < bases.size(); ++b) {
        long worst_t = -1;
        double worst_g = 0.0;
        for (long s = 0; s < N; ++s) {
          const std::vector<double>& x = g[b * static_cast<size_t>(N) + static_cast<size_t>(s)];
          for (size_t k = 0; k < x.size(); ++k) {
            out.worst[k] = std::max(out.worst[k], x[k]);
            if (x[k] > worst_g) worst_g = x[k], worst_t = s;
          }
        }
        if (worst_t < 0) continue;
        Point p = bases[b];
        p.stream = stream_of(worst_t);
        const bool known = std::any_of(r_.scenarios.begin(), r_.scenarios.end(), [&](const Scenario& x) {
          return x.noise_seed == c_.seed && x.point.values == p.values && x.point.stream == p.stream &&
                 std::memcmp(x.point.factors.data(), p.factors.data(), sizeof(double) * kNumFactors) == 0;
        });
        if (known) continue;
        const std::string origin =
            "noise stream " + std::to_string(p.stream) + " of synthesis.seed at " + base_where[b];
        if (out.found_by.empty()) out.found_by = origin;
        r_.scenarios.push_back(Scenario{p, c_.seed, iteration, origin});
        ++out.added;
      }
    }
    // The violators' held values give the size of each violation (a slip's friction is the
    // motion's mu, not +inf): the cut the next inner step meets.
    std::vector<PointEvaluation> e(found.size());
    parallel_for_samples(
        static_cast<long>(found.size()), LoopSchedule{o_.threads, 1},
        [&](long i) { e[static_cast<size_t>(i)] = evaluate_point(sy, found[static_cast<size_t>(i)]); },
        [] { return stop_requested(); });
    if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
    out.evaluations += static_cast<long>(found.size());
    r_.simulations += static_cast<long>(found.size());
    for (size_t i = 0; i < found.size(); ++i) {
      const std::vector<double> g = scenario_constraints(reqs, r_.scales, e[i].held);
      for (size_t k = 0; k < g.size(); ++k) {
        out.worst[k] = std::max(out.worst[k], g[k]);
      }
      const bool known = std::any_of(r_.scenarios.begin(), r_.scenarios.end(), [&](const Scenario& s) {
        return s.noise_seed == sy.campaign.seed && s.point.values == found[i].values &&
               s.point.stream == found[i].stream &&
               std::memcmp(s.point.factors.data(), found[i].factors.data(), sizeof(double) * kNumFactors) ==
                   0;
      });
      if (known) continue;
      r_.scenarios.push_back(Scenario{found[i], sy.campaign.seed, iteration, where[i]});
      ++out.added;
    }
    // A level that failed as the robot runs (a design failure, say) with every held violation
    // <= 0 still fails: its first failed requirement counts as violated.
    bool pass = true;
    for (const auto& [L, axis] : levels)
      pass = pass && L.pass;
    if (!pass && out.certified()) {
      int k = 0;
      for (const auto& [L, axis] : levels)
        if (!L.pass) {
          k = std::max(0, L.worst_requirement);
          break;
        }
      out.worst[static_cast<size_t>(k)] = std::max(out.worst[static_cast<size_t>(k)], 1e-12);
    }
    if (o_.progress) {
      std::fprintf(
          stderr, "synthesize: iteration %d: |S| = %ld, adversary %s (%ld simulations), %d scenarios added\n",
          iteration, static_cast<long>(r_.scenarios.size()) - out.added,
          out.certified() ? "finds no violation" : ("finds " + out.found_by).c_str(), out.evaluations,
          out.added);
    }
    return out;
  }

private:
  const CampaignStudy& study_;
  const SynthesisConfig& c_;
  const MarginConfig& mc_;
  const SynthesisOptions& o_;
  SynthesisResult& r_;
};

} // namespace

Verification verify_gains(const CampaignStudy& sy, const SynthesisConfig& c, const MarginConfig& mc,
                          const SynthesisOptions& o, bool certified) {
  Verification v;
  const std::vector<Requirement> reqs = requirement_list(sy.requirements, sy.controller);
  const long n = sy.campaign.samples;
  const Sampler sampler(sy.campaign.design, sy.uncertainty, n, sy.campaign.seed);
  std::vector<margin::PointCheck> rows(static_cast<size_t>(n));
  parallel_for_samples(
      n, LoopSchedule{o.threads, 1},
      [&](long i) {
        // Campaign sample i of the certified study, as `bipedmc campaign` runs it.
        rows[static_cast<size_t>(i)] =
            margin::check_point(sy, sy.uncertainty, reqs, sampler.sample(i), sampler.factor_values(i),
                                SensingStream{sampler.seed(), static_cast<std::uint64_t>(i)});
      },
      [] { return stop_requested(); });
  if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
  v.samples = n;
  v.simulations += n;
  v.met.assign(reqs.size(), 0);
  for (const margin::PointCheck& p : rows) {
    ++v.status[static_cast<size_t>(p.metrics.status)];
    for (size_t q = 0; q < reqs.size(); ++q)
      v.met[q] += p.met[q] ? 1 : 0;
    v.all_met += p.all_met ? 1 : 0;
  }
  v.has_target = sy.requirements.yield > 0.0;
  if (v.has_target) v.yield = decide_yield(v.all_met, n, sy.requirements.yield, sy.requirements.confidence);
  if (!(c.verify_margins && certified)) return v;
  margin::MarginOptions mo;
  mo.threads = o.threads;
  mo.seed = sy.campaign.seed;
  mo.progress = false;
  mo.oat = false;
  mo.probabilistic = false;
  mo.control_rate = mo.delay = sy.implementation.sampled();
  const margin::MarginResult m = margin::run_margins(sy, mc, mo);
  v.has_margins = true;
  v.k_parameters = m.parameters.det.k_pass;
  v.capped_parameters = m.parameters.det.capped;
  v.k_initial = m.initial.det.k_pass;
  v.capped_initial = m.initial.det.capped;
  v.k_control_period = mo.control_rate ? m.control_period.det.k_pass : kNaN;
  v.k_delay = mo.delay ? m.delay.det.k_pass : kNaN;
  v.margin_headline = margin::headline_sentence(m);
  v.simulations += m.simulations;
  return v;
}

namespace {

Infeasibility explain(const SynthesisResult& r) {
  Infeasibility f;
  const Iteration* last = r.oa.last();
  if (last == nullptr) return f;
  const std::vector<double>& w = last->adversary.worst;
  for (size_t k = 0; k < w.size(); ++k)
    if (f.requirement < 0 || w[k] > f.violation) f.requirement = static_cast<int>(k), f.violation = w[k];
  if (f.requirement < 0) return f;
  const Requirement& q = r.requirements[static_cast<size_t>(f.requirement)];
  const double scale = r.scales[static_cast<size_t>(f.requirement)];
  f.where = last->adversary.found_by;
  std::ostringstream s;
  s << "no gains in the box were certified in " << r.oa.iterations.size() << " iteration(s): " << q.name
    << " binds";
  const bool pulled_off =
      q.kind == RequirementKind::kMu && f.violation >= kViolationCap && f.violation < kPenalty;
  switch (pulled_off ? RequirementKind::kContactKept : q.kind) {
  case RequirementKind::kContactKept:
    f.needed_limit = kNaN;
    if (pulled_off) {
      // scenario_constraints' continuation: kViolationCap + (-min F_y) / 10 N.
      s << " (the worst point pulls a foot off the ground: min F_y = "
        << fmt(-(f.violation - kViolationCap) * 10.0)
        << " N with the contact held; no friction limit repairs it)";
    } else {
      s << " (normalised violation " << fmt(f.violation) << ")";
    }
    break;
  case RequirementKind::kTracking:
  case RequirementKind::kMu:
  case RequirementKind::kPeakTau:
    f.needed_limit = q.limit + f.violation * scale;
    s << " (the final gains reach " << fmt(f.needed_limit) << " " << q.units << " where the limit is "
      << fmt(q.limit) << "; a limit of " << fmt(f.needed_limit) << " would pass this worst case)";
    break;
  case RequirementKind::kNormalForce:
    f.needed_limit = q.limit - f.violation * scale;
    s << " (min F_y reaches " << fmt(f.needed_limit) << " N where " << fmt(q.limit) << " N is required)";
    break;
  default:
    f.needed_limit = kNaN;
    s << " (normalised violation " << fmt(f.violation) << ")";
    break;
  }
  if (f.violation >= kPenalty)
    s << "; the worst point is a failure no limit repairs (a lost contact held, a design failure)";
  s << "; found by " << f.where;
  f.statement = s.str();
  return f;
}

} // namespace

std::vector<double> scenario_constraints(const std::vector<Requirement>& reqs,
                                         const std::vector<double>& scales, const SampleMetrics& held) {
  std::vector<double> g(reqs.size());
  for (size_t k = 0; k < reqs.size(); ++k) {
    const Requirement& q = reqs[k];
    const double v = margin::held_violation(q, held);
    if (q.kind == RequirementKind::kMu && v == std::numeric_limits<double>::infinity() &&
        (held.status == SimStatus::kOk || is_contact_failure(held.status))) {
      // The held motion pulls a foot off the ground (F_y <= 0: mu_required = +inf).  The
      // friction requirement then continues past the cap by how far the foot is pulled:
      // kViolationCap + (-min F_y) / 10 N, below the penalty, so that the inner step still sees
      // which gains pull less.
      const double min_fy = std::min(held.at(kMinNormalForce, 0), held.at(kMinNormalForce, 1));
      g[k] = std::isfinite(min_fy) ? std::min(kViolationCap + std::max(0.0, -min_fy) / 10.0, 0.99 * kPenalty)
                                   : kPenalty;
      continue;
    }
    g[k] = clamp_penalty(v / scales[k]);
  }
  return g;
}

std::vector<Scenario> first_scenarios(const CampaignStudy& study, const SynthesisConfig& c) {
  std::vector<Scenario> S;
  for (int k = 0; k < kNumStructuredCorners; ++k)
    S.push_back(Scenario{Point::free(structured_corner(study.uncertainty, k)), study.campaign.seed, -1,
                         "corner " + corner_label(k)});
  if (c.samples > 0) {
    const Sampler sampler(study.campaign.design, study.uncertainty, c.samples, c.seed);
    for (long j = 0; j < c.samples; ++j) {
      Point p = Point::sample(sampler, j);
      S.push_back(Scenario{p, c.seed, -1, "sample " + std::to_string(j)});
    }
  }
  return S;
}

void validate_synthesis(const CampaignStudy& study, const SynthesisConfig& c) {
  const std::string file = study_file_name(study);
  if (!has_requirements(study.requirements))
    throw StudyError(
        file, "requirements",
        "robust synthesis needs the constraints: give at least one requirement in [requirements]");
  validate_gain_variables(study, c, file);
  if (c.samples > 0 && c.seed == study.campaign.seed)
    throw StudyError(
        file, "synthesis.seed",
        "equals campaign.seed: the verification campaign would reuse the samples the gains are tuned on");
  const bool front = c.objective == "box_scale" || c.box_scale_lo != 1.0 || c.box_scale_hi != 1.0;
  if (front && (!c.distributions.empty() || !c.integral_starts.empty()))
    throw StudyError(
        file, c.distributions.empty() ? "synthesis.integral_start" : "synthesis.distribution",
        "structural choices are enumerated at the study's own box: leave box_scale at 1 (and the "
        "objective not box_scale), or run one study per choice");
  if (c.objective == "box_scale" && !(c.box_scale_lo < c.box_scale_hi))
    throw StudyError(
        file, "synthesis.box_scale",
        "objective \"box_scale\" maximises k in box_scale = [lo, hi]: give a range with lo < hi");
}

SynthesisResult synthesize(const CampaignStudy& study, const SynthesisConfig& c, const MarginConfig& mc,
                           const SynthesisOptions& o, const SynthesisResult* resume) {
  validate_synthesis(study, c);
  SynthesisResult r;
  if (resume != nullptr) r = *resume;
  r.variables = gain_variables(study.controller, c);
  r.requirements = requirement_list(study.requirements, study.controller);
  r.scales.clear();
  for (const Requirement& q : r.requirements)
    r.scales.push_back(std::isfinite(q.limit) && q.limit != 0.0 ? std::abs(q.limit) : 1.0);
  if (resume == nullptr) r.scenarios = first_scenarios(study, c);
  if (r.complete) return r;
  BipedProblem problem(study, c, mc, o, r);
  Options oo;
  oo.method = c.method;
  oo.inner_evaluations = c.inner_evaluations;
  oo.inner_starts = c.inner_starts;
  oo.max_iterations = c.iterations;
  oo.constraint_margin = c.constraint_margin;
  oo.seed = static_cast<unsigned long>(c.seed);
  const std::vector<double> y0(r.variables.size(), 0.0); // the study's own gains
  Result previous = r.oa; // the adversary numbers its iteration by r.oa, kept current by the checkpoint
  r.oa = solve(
      problem, y0, oo, std::move(previous),
      [&](const Result& partial) {
        r.oa = partial;
        if (o.checkpoint) o.checkpoint(r);
      },
      [] { return stop_requested(); });
  if (stop_requested()) throw SearchInterrupted(g_stop_signal.load());
  r.certified = r.oa.certified;
  r.y = r.oa.last() != nullptr ? r.oa.last()->x : y0;
  const CampaignStudy sy = apply_variables(study, r.variables, r.y);
  r.gains = sy.controller;
  r.velocity_filter = sy.implementation.velocity_filter;
  if (!r.certified) r.infeasibility = explain(r);
  if (o.verify) {
    r.verification = verify_gains(sy, c, mc, o, r.certified);
    r.simulations += r.verification.simulations;
  }
  r.complete = true;
  return r;
}

std::string synthesis_summary(const CampaignStudy& study, const SynthesisConfig& c,
                              const SynthesisResult& r) {
  std::ostringstream s;
  s << "synthesis       " << (r.certified ? "certified" : "not certified") << " after "
    << r.oa.iterations.size() << " iteration(s), " << r.scenarios.size() << " scenarios, " << r.simulations
    << " simulations\n";
  // objective box_scale: each point of its front minimises the change (box_scale_front.hpp).
  s << "objective       " << (c.objective == "box_scale" ? std::string("change") : c.objective);
  if (const Iteration* last = r.oa.last()) s << " = " << fmt(last->objective);
  s << "\n";
  s << "gains          ";
  for (size_t k = 0; k < r.variables.size(); ++k)
    s << " " << r.variables[k].name << " " << fmt(r.variables[k].base * std::exp(r.y[k])) << " (x"
      << fmt(std::exp(r.y[k]), 3) << ")";
  s << "\n";
  if (!r.certified) s << "infeasible      " << r.infeasibility.statement << "\n";
  const Verification& v = r.verification;
  s << "verification    " << v.all_met << " of " << v.samples << " fresh samples (campaign.seed "
    << study.campaign.seed << ") meet every requirement";
  if (v.has_target)
    s << ", yield " << fmt(v.yield.estimate) << " in [" << fmt(v.yield.lo) << ", " << fmt(v.yield.hi) << "] ("
      << fmt(100.0 * v.yield.level, 3) << " %): " << to_string(v.yield.verdict);
  s << "\n";
  if (v.has_margins) {
    s << "margins         k*_det parameters " << (v.capped_parameters ? ">= " : "") << fmt(v.k_parameters)
      << ", initial state " << (v.capped_initial ? ">= " : "") << fmt(v.k_initial);
    if (std::isfinite(v.k_control_period))
      s << ", control period x" << fmt(v.k_control_period) << " (f_min "
        << fmt(study.implementation.control_rate / v.k_control_period) << " Hz)";
    if (std::isfinite(v.k_delay)) s << ", delay " << fmt(v.k_delay) << " periods";
    s << "\n";
  }
  return s.str();
}

} // namespace bipedmc::synthesis
