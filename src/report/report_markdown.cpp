#include "report/report_markdown.hpp"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/sample_metrics.hpp"
#include "report/headline_text.hpp"

namespace bipedmc {

namespace {

using report_text::fmt; // the report's numbers, as report_html writes them (headline_text.hpp)
using report_text::shown;

const HeadlineSummary* find_metric(const RobustnessReport& r, const std::string& name) {
  for (const HeadlineSummary& m : r.metrics) {
    if (name == m.headline->name) return &m;
  }
  return nullptr;
}

/// `text` with '|' escaped, for a Markdown table cell.
std::string table_cell(const std::string& text) {
  std::string out;
  for (const char c : text)
    out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

/// A vector as "(a, b, c)" with `precision` significant digits, or "a on every link" style when
/// all entries are equal (`all`: the words for "every entry").
template <class V> std::string vec_text(const V& v, const char* all = nullptr, int precision = 4) {
  bool equal = true;
  for (Eigen::Index k = 1; k < v.size(); ++k)
    equal = equal && v[k] == v[0];
  if (equal && all != nullptr) return fmt(v[0], precision) + " " + all;
  std::string out = "(";
  for (Eigen::Index k = 0; k < v.size(); ++k)
    out += (k ? ", " : "") + fmt(v[k], precision);
  return out + ")";
}

/// Which actuator, foot or coordinate a multi-column headline's worst value is in.
std::string worst_where(const HeadlineSummary& m) {
  if (m.worst_column < 0) return "";
  const std::vector<std::string> names = column_names(kMetrics[m.headline->metric].column_set);
  if (static_cast<size_t>(m.worst_column) >= names.size()) return "";
  return " (" + names[static_cast<size_t>(m.worst_column)] + ")";
}

/// "control at 1000 Hz with zero-order hold, delay 0.5 periods; torque limits ..." or "the ideal
/// continuous-time law, exact measurements, unlimited torque" ([implementation], src/sim/implementation.md).
std::string implementation_text(const ImplementationConfig& im) {
  if (im.ideal())
    return "the ideal continuous-time law, exact measurements, unlimited torque, no joint friction";
  std::ostringstream s;
  if (im.sampled())
    s << "control at " << fmt(im.control_rate) << " Hz with zero-order hold, delay " << fmt(im.delay)
      << " periods";
  else
    s << "continuous-time law";
  if (im.limited()) {
    s << "; torque limits";
    for (int j = 1; j < kNumActuators; ++j)
      s << (j > 1 ? ", " : " ") << kActuatorNames[static_cast<size_t>(j)] << " "
        << (im.torque_limit[j] > 0.0 ? fmt(im.torque_limit[j]) + " N m" : std::string("unlimited"));
  }
  if (im.actuator_lag > 0.0) s << "; actuator lag " << fmt(1e3 * im.actuator_lag) << " ms";
  if (im.rate_limit > 0.0) s << "; torque rate limit " << fmt(im.rate_limit) << " N m/s";
  if (im.ground_mu > 0.0) s << "; ground friction mu = " << fmt(im.ground_mu) << " (slip ends a sample)";
  if (im.joint_friction()) s << "; plant-only joint friction";
  s << " (src/sim/implementation.md)";
  return s.str();
}

/// The study the campaign tested: the box, the gains and the bound the gains promise.
void study_markdown(std::ostringstream& md, const RobustnessReport& r) {
  const CampaignStudy& st = r.study;
  const UncertaintyConfig& u = st.uncertainty;
  const ControllerConfig& c = st.controller;
  const bool one_sided = u.side == BoundSide::kOneSided;
  md << "## What was tested\n\n";
  md << "- **Uncertainty box** (" << r.mode << ", " << r.side << ": each relative error in "
     << (one_sided ? "[0, E], the paper's phi_hat = (1 + E) phi" : "[-E, +E]") << "; "
     << (u.mode == UncertaintyMode::kModelError ? "the controller's model is off, the plant nominal"
                                                : "the plant is off, the controller's model nominal")
     << "): masses E = " << vec_text(u.bound.m, "on every link") << ", inertias "
     << vec_text(u.bound.I, "on every link") << ", lengths " << vec_text(u.bound.l, "on every link")
     << ", CoM offsets " << vec_text(u.bound.d, "on every link") << " (links rear shank, rear thigh, torso, "
     << "front thigh, front shank); inside it: " << r.distribution << " (src/uq/README.md).\n";
  if (u.p_error_bound.isZero() && u.p_dot_error_bound.isZero())
    md << "- **Initial state**: on the reference (no post-impact error sampled).\n";
  else
    md << "- **Initial state errors** (symmetric): p(0) - p_d(0) within +-(" << fmt(1e3 * u.p_error_bound[0])
       << " mm, " << fmt(1e3 * u.p_error_bound[1]) << " mm, " << fmt(1e3 * u.p_error_bound[2])
       << " mrad), p_dot(0) - p_dot_d(0) within +-(" << fmt(1e3 * u.p_dot_error_bound[0]) << " mm/s, "
       << fmt(1e3 * u.p_dot_error_bound[1]) << " mm/s, " << fmt(1e3 * u.p_dot_error_bound[2])
       << " mrad/s).\n";
  md << "- **Sampling**: " << r.samples << " samples, " << r.design << " design, seed " << r.seed << ".\n";
  if (u.factors.any()) {
    // [implementation_uncertainty]: further dimensions of the same design (src/campaign/README.md).
    md << "- **Implementation factors** (further dimensions of the design, per sample in place of "
          "[implementation]'s value):";
    const char* sep = " ";
    for (int f = 0; f < kNumFactors; ++f) {
      const FactorRange& fr = u.factors.range[static_cast<size_t>(f)];
      if (!fr.varied()) continue;
      md << sep << kFactorInfo[static_cast<size_t>(f)].name << " in [" << fmt(fr.lo) << ", " << fmt(fr.hi)
         << "] " << kFactorInfo[static_cast<size_t>(f)].unit
         << (u.factors.log_spaced(f) ? " (log-uniform)" : "");
      sep = ", ";
    }
    md << ".\n";
  }
  md << "- **Gains**: Lambda = " << vec_text(c.Lambda) << " 1/s, epsilon = " << vec_text(c.epsilon)
     << " (m/s, m/s, rad/s), sigma = " << vec_text(c.sigma)
     << " (m/s^2, m/s^2, rad/s^2), eta = " << vec_text(c.eta) << " N m, alpha = ";
  if (c.alpha_from_epsilon)
    md << "designed per sample by (21) from epsilon with safety " << fmt(c.alpha_safety);
  else
    md << vec_text(c.alpha) << " (s/m, s/m, s/rad)";
  md << ", K_min = " << fmt(c.k_min) << ", switching " << to_string(c.switching) << ", torque distribution "
     << to_string(c.distribution) << ".\n";
  md << "- **Implementation**: " << implementation_text(st.implementation)
     << (u.factors.any() ? ", except the implementation factors above, drawn per sample" : "") << ".\n";
  md << "- **Boundary-layer bound** 2 eps_i / (e Lambda_i), the tracking error the gains promise while |s_i| "
        "<= eps_i: x_h "
     << fmt(1e6 * r.boundary_layer_bound[0]) << " µm, y_h " << fmt(1e6 * r.boundary_layer_bound[1])
     << " µm, theta_3 " << fmt(1e3 * r.boundary_layer_bound[2]) << " mrad.\n\n";
}

/// The verdict and the yield of every requirement (only for a study with requirements).
void requirements_markdown(std::ostringstream& md, const RequirementResults& q) {
  if (q.has_target) {
    const YieldVerdict& v = q.verdict;
    md << "## Verdict: " << to_string(v.verdict) << "\n\n";
    md << "Required: P(every requirement met) >= " << fmt(v.target) << " at " << fmt(100.0 * v.level)
       << " % confidence.  Observed: " << v.k << " of " << v.n << " samples, yield " << fmt(v.estimate)
       << ", Clopper-Pearson interval [" << fmt(v.lo) << ", " << fmt(v.hi) << "]";
    if (v.verdict == Verdict::kPass) md << " lies at or above the target.\n\n";
    if (v.verdict == Verdict::kFail) md << " lies below the target.\n\n";
    if (v.verdict == Verdict::kInconclusive) {
      md << " straddles the target: ";
      if (v.more_samples > 0)
        md << "about " << v.more_samples << " more samples at this yield would decide it.\n\n";
      else
        md << "the observed yield equals the target, more samples cannot decide it.\n\n";
    }
  } else {
    md << "## Requirements\n\n";
  }
  // Each requirement over the samples the design gave a controller; the design, and all of them
  // together, over every done sample.
  const long with_controller = q.done - q.design_failures;
  const auto yield = [](long k, long n) {
    return n > 0 ? fmt(static_cast<double>(k) / static_cast<double>(n)) : "n/a";
  };
  md << "| requirement | condition | met | yield |\n|---|---|---|---|\n";
  if (q.design_failures > 0)
    md << "| design | the offline design of (20)-(21) gives a controller | " << with_controller << "/"
       << q.done << " | " << yield(with_controller, q.done) << " |\n";
  for (size_t k = 0; k < q.list.size(); ++k)
    md << "| " << q.list[k].name << " | " << table_cell(q.list[k].condition) << " | " << q.met[k] << "/"
       << with_controller << " | " << yield(q.met[k], with_controller) << " |\n";
  md << "| all | every requirement" << (q.design_failures > 0 ? ", and a controller" : "") << " | "
     << q.all_met << "/" << q.done << " | " << yield(q.all_met, q.done) << " |\n\n";
  md << "A sample meets a requirement when its metric is within the bound.  A failed sample breaks the "
        "requirement its failure belongs to: a slip the friction requirement (mu_required), a lost contact "
        "the friction, normal-force and contact requirements, another closed-loop failure (kinematics, "
        "integration, numerical) every requirement; the others it is judged on by its values up to the "
        "failure (one it already broke is broken), so that the yields differ and the binding requirement "
        "shows.  A failed sample never counts toward `all`.";
  if (q.design_failures > 0)
    md << "  The " << q.design_failures
       << " samples the design gave no controller are counted by the `design` row, and each requirement's "
          "yield is over the "
       << with_controller << " samples with one.";
  md << "\n\n";
}

/// A headline's worst value: the number, or the failures that rank beyond every value.
std::string worst_cell(const HeadlineSummary& m) {
  const Headline& h = *m.headline;
  if (m.censored == 0)
    return shown(h, m.worst) + worst_where(m) + " | " + std::to_string(m.worst_sample.index);
  std::string cell = "failed (" + std::to_string(m.censored) + ")";
  if (m.worst_completed_sample.index >= 0)
    cell +=
        "; ok: " + shown(h, m.worst_completed) + " (#" + std::to_string(m.worst_completed_sample.index) + ")";
  return cell + " | " + std::to_string(m.worst_sample.index) + " (" + to_string(m.worst_status) + ")";
}

} // namespace

std::string report_markdown(const RobustnessReport& r) {
  std::ostringstream md;
  md << "# Robustness report: " << r.study_name << "\n\n";
  md << "Campaign `" << r.file << "`: " << r.samples << " samples (" << r.design << " design, seed " << r.seed
     << ", " << r.mode << ", " << r.side << " box"
     << (r.distribution == "uniform, independent" ? "" : ", " + r.distribution) << "), " << r.done
     << " done: " << r.complete_trajectories << " ended ok, " << r.closed_loop_failure_rate.k
     << " failed in closed loop, " << r.design_failure_rate.k << " had no controller (design).\n\n";
  if (!r.requirements.list.empty())
    requirements_markdown(md, r.requirements);
  else
    md << "No verdict: the study states no `[requirements]` (src/requirements/README.md), so the report "
          "describes the campaign without judging it.\n\n";
  if (!r.missing_metrics.empty())
    md << "Metrics not in this file (it was written by an older bipedmc): " << r.missing_metrics
       << "; nothing below is computed from them (run the campaign again to have them).\n\n";
  study_markdown(md, r);
  md << "## Outcomes\n\n| status | class | samples |\n|---|---|---|\n";
  for (int c = 0; c < kNumSimStatus; ++c) {
    const auto st = static_cast<SimStatus>(c);
    md << "| " << to_string(st) << " | " << failure_class(st) << " | " << r.status[static_cast<size_t>(c)]
       << " |\n";
  }
  const auto rate_text = [](const RateEstimate& e) {
    return fmt(e.estimate) + " (" + std::to_string(e.k) + "/" + std::to_string(e.n) + ", " +
           fmt(100 * e.level) + " % Clopper-Pearson interval [" + fmt(e.lo) + ", " + fmt(e.hi) + "])";
  };
  const RateEstimate& fr = r.failure_rate;
  const RateEstimate& mr = r.mu_exceedance_rate;
  md << "\nFailure rate " << rate_text(fr) << ", of which:\n\n";
  md << "- **design**: the offline design of (20)-(21) gives no controller for "
     << rate_text(r.design_failure_rate)
     << " of the box (design_infeasible: nu_i >= 1 in (20); design_unreachable: the estimated model cannot "
        "reach the reference)"
     << (r.design_failure_rate.k > 0 ? ", a finding about the design method, not the robot" : "") << ";\n";
  md << "- **closed loop**: of the samples with a controller, " << rate_text(r.closed_loop_failure_rate)
     << " failed as they ran (slip, contact_lost, kinematics, integration, numerical).\n\n";
  md << "Fraction needing mu > " << fmt(r.mu_limit) << ": " << rate_text(mr)
     << ", over the samples with a controller, every closed-loop failure counted as an exceedance (a slip "
        "needed more friction than the ground has, a lost contact more than any; src/campaign/README.md, "
        "\"Failures\").\n\n";
  if (r.worst_case_n == r.done) {
    md << "Probabilistic worst case: with confidence " << 1.0 - r.delta << ", a new parameter set exceeds a "
       << "sampled worst case with probability at most " << fmt(r.epsilon) << " (n = " << r.worst_case_n
       << "; " << r.valid_for_design << ").\n\n";
  } else {
    // Over the samples that ended ok only: the statement is conditional on ending ok; the
    // samples that did not are the failure rates above, not exceedances of a finite worst case.
    md << "Probabilistic worst case, conditional on ending ok: with confidence " << 1.0 - r.delta
       << ", a new parameter set that ends ok exceeds the worst case of the samples that did with "
          "probability at most "
       << fmt(r.epsilon) << " (n = " << r.worst_case_n << " ok of " << r.done << " done; the "
       << r.done - r.worst_case_n << " that failed are counted by the failure rates above; "
       << r.valid_for_design << ").\n\n";
  }

  // Two tables, so that every column holds one quantile: the bad tail of a "larger is worse"
  // metric is its 90 / 99 % quantile, of a "low is bad" one its 10 / 1 % quantile.
  md << "## Headline metrics\n\n";
  const auto quantile_cells = [&md](const HeadlineSummary& m) {
    for (const QuantileRow& q : m.quantiles)
      md << " | " << report_text::quantile_cell(m, q, report_text::kPlain);
  };
  for (const bool larger_is_worse : {true, false}) {
    md << (larger_is_worse
               ? "Larger is worse:\n\n| metric | unit | worst | sample | median [CI] | q90 [CI] | "
                 "q99 [CI] |\n"
               : "\nLow is bad (the bad tail is the low quantiles):\n\n| metric | unit | worst | "
                 "sample | median [CI] | q10 [CI] | q1 [CI] |\n")
       << "|---|---|---|---|---|---|---|\n";
    for (const HeadlineSummary& m : r.metrics) {
      if (m.n == 0 || m.headline->larger_is_worse != larger_is_worse) continue;
      const Headline& h = *m.headline;
      md << "| " << h.name << " | " << h.display_units << " | " << worst_cell(m);
      quantile_cells(m);
      md << " |\n";
    }
  }
  md << "\nIntervals are distribution-free order-statistic intervals at 95 %; + marks the one-sided bound N "
        "supports where it cannot give a two-sided interval at that level (q99 and q1 need N >= ~300), * an "
        "interval that reaches neither.  Values in the units shown (the JSON report is in SI).  Over the "
        "samples "
        "with a controller: a sample that failed in closed loop is a censored observation (its value is "
        "known "
        "only up to the failure, or a slip needed more friction than the ground has) and ranks beyond every "
        "value of the samples that ended ok; the worst is then \"failed\", with the worst ok value beside "
        "it, "
        "and a quantile or interval end that falls among the failed samples is not identifiable: it reads "
        "\"> v\" (\"< v\" for low-is-bad), v the worst ok value.\n\n";
  md << "| metric | definition |\n|---|---|\n";
  for (const Headline& h : kHeadlines)
    md << "| " << h.name << " | " << table_cell(h.definition) << " |\n";
  md << "\n";

  md << "## Lyapunov conditions (20)-(21) along the trajectories\n\n";
  const LyapunovSummary& ly = r.lyapunov;
  const std::string failed_note = ly.failed > 0 ? " (the " + std::to_string(ly.failed) +
                                                      " that failed in closed loop count as not holding)"
                                                : "";
  md << "- samples with realized nu_i < 1 for all i: " << ly.nu_below_one << " of " << ly.n << failed_note
     << "\n";
  md << "- samples with alpha margin >= 1 for all i: " << ly.alpha_margin_at_least_one << " of " << ly.n
     << failed_note << "\n";
  const auto worst_of = [&r](const char* name) {
    const HeadlineSummary* m = find_metric(r, name);
    if (m == nullptr || std::isnan(m->worst_completed)) return std::string("n/a (no sample ended ok)");
    return fmt(m->worst_completed) + " (sample " + std::to_string(m->worst_completed_sample.index) + ")";
  };
  md << "- worst realized nu: " << worst_of("nu_realized")
     << "; worst alpha margin: " << worst_of("alpha_margin") << "\n";
  md << "- realized K_min (min diagonal of C C_hat^-): " << fmt(ly.k_min_realized) << " (design assumes "
     << fmt(ly.k_min_design) << ")\n";
  const nlohmann::json left_layer(ly.margin_held_but_left_layer);
  md << "- samples where the margin held but |s| left the boundary layer: " << left_layer.size()
     << (left_layer.empty() ? "" : " " + left_layer.dump()) << "\n\n";

  const FrictionSummary& fs = r.friction;
  md << "## Friction\n\n";
  md << "- torque distribution: " << fs.distribution << "\n";
  md << "- required mu: median "
     << (std::isinf(fs.mu_required_median) ? std::string("failed") : fmt(fs.mu_required_median))
     << ", worst ";
  if (fs.failed == 0) {
    md << fmt(fs.mu_required_worst);
  } else {
    md << "failed (" << fs.failed << " of " << fs.n << " samples with a controller";
    if (fs.slip > 0)
      md << "; " << fs.slip << " slipped: they needed more than ground_mu = " << fmt(fs.ground_mu);
    if (fs.contact_lost > 0) md << "; " << fs.contact_lost << " lost contact: no mu holds a lifting foot";
    if (fs.failed > fs.slip + fs.contact_lost)
      md << "; " << fs.failed - fs.slip - fs.contact_lost << " failed otherwise";
    md << "; ranked beyond every value, as in the headline), worst of the samples that ended ok "
       << fmt(fs.mu_required_worst_completed);
  }
  md << "\n";
  md << "- centre-of-mass lower bound |F_x|/F_y of the total ground force (no split between the feet needs "
        "less): median "
     << fmt(fs.mu_com_bound_median) << ", worst " << fmt(fs.mu_com_bound_worst) << "\n";
  md << "- required mu above that bound, per sample: median +" << fmt(100.0 * fs.excess_median, 3)
     << " %, worst +" << fmt(100.0 * fs.excess_worst, 3)
     << " % (distribution = \"friction_optimal\" plans the split to meet it"
     << (fs.failed > 0 ? "; over the samples that ended ok: a failed one has no whole-DSP ratio" : "")
     << ")\n\n";

  md << "## Sensitivity (partial rank correlation, top 5 per metric by |PRCC|, as in the figure of "
        "analysis/plot_campaign.py)\n\n| metric | most influential parameters (PRCC) |\n|---|---|\n";
  bool any_sensitivity = false;
  for (const Sensitivity& s : r.sensitivity)
    any_sensitivity = any_sensitivity || s.computed;
  if (!any_sensitivity)
    md << "| (none) | no rank correlation: "
       << (r.complete_trajectories == 0 ? "no sample ended ok (every one failed or had no controller)"
                                        : "too few samples with a value for the coordinates")
       << " |\n";
  for (size_t k = 0; k < r.sensitivity.size(); ++k) {
    const Sensitivity& s = r.sensitivity[k];
    if (s.constant) {
      md << "| " << kHeadlines[k].name << " | none: the same value in every sample |\n";
      continue;
    }
    if (!s.computed) continue;
    md << "| " << kHeadlines[k].name << " |";
    int shown = 0;
    for (int c : s.ranking) {
      if (shown++ == 5) break;
      const auto at = static_cast<size_t>(std::find(s.coords.begin(), s.coords.end(), c) - s.coords.begin());
      md << " " << coordinate_name(c) << " (" << fmt(s.prcc[at], 2) << ")";
    }
    md << " |\n";
  }
  if (r.search_section == SearchSection::kStored) {
    md << "\n## Worst-case search\n\n| objective | sampled max | worst structured corner | after the search "
          "| best point's status | "
          "evaluations |\n|---|---|---|---|---|---|\n";
    for (const WorstCaseObjective& o : r.search.objectives) {
      const int evals = run_evaluations(o);
      const WorstCaseRun* best = best_run(o);
      std::string corner = "not evaluated";
      if (o.corner_best >= 0 && static_cast<size_t>(o.corner_best) < r.search.corners.size()) {
        const WorstCaseCorner& c = r.search.corners[static_cast<size_t>(o.corner_best)];
        corner = fmt(o.corner_max) + " (" + c.label +
                 (c.metrics.status != SimStatus::kOk ? ", " + std::string(to_string(c.metrics.status)) : "") +
                 ")";
      }
      std::string sampled =
          std::isnan(o.sampled_max) ? std::string("n/a (no sample has a value)") : fmt(o.sampled_max);
      if (o.sampled_failures > 0)
        sampled = std::isnan(o.sampled_max)
                      ? "n/a (all " + std::to_string(o.sampled_failures) + " failed)"
                      : sampled + " (" + std::to_string(o.sampled_failures) + " failed)";
      const std::string status = best == nullptr        ? std::string("n/a")
                                 : !r.search.has_status ? std::string("not stored")
                                                        : std::string(to_string(best->best_metrics.status));
      md << "| " << o.name << " | " << sampled << " | " << corner << " | " << fmt(o.searched_max) << " | "
         << status << " | " << evals << " |\n";
    }
    if (r.search.method == "compass")
      md << "\nA compass search over the parameter box from the worst samples (src/campaign/README.md).\n";
    else
      md << "\nThe " << r.search.corners.size()
         << " structured corners (each group m, I, l, d at its lower - or upper + bound) are always "
            "evaluated; then the search over the parameter box ("
         << r.search.method
         << "), started from the worst samples and corners of each objective (src/campaign/README.md).  It "
            "ranks every point with the contact held: a slip or a lost contact does not end the motion it "
            "sees, so that it climbs to the uncensored worst value (the motion is the same up to the "
            "failure); "
            "another closed-loop failure ranks beyond every value, and a point the design gives no "
            "controller "
            "is never the worst.  The best point's status is that of the robot as it runs.\n";
  } else if (r.search_section == SearchSection::kNotStored) {
    md << "\n## Worst-case search\n\nNot in the campaign file (the campaign ran with --no-search, is not "
          "complete, or was written by an older bipedmc): `bipedmc search "
       << r.file << "` runs it and stores it.\n";
  }
  if (!r.first_failures.empty()) {
    md << "\n## First failed samples\n\n| sample | status | reason |\n|---|---|---|\n";
    for (const FailedSample& f : r.first_failures)
      md << "| " << f.index << " | " << to_string(f.status) << " | " << f.message << " |\n";
  }
  return md.str();
}

std::string what_was_tested_markdown(const RobustnessReport& r) {
  std::ostringstream md;
  study_markdown(md, r);
  return md.str();
}

} // namespace bipedmc
