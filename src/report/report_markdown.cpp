#include "report/report_markdown.hpp"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/sample_metrics.hpp"

namespace bipedmc {

namespace {

/// A number with `precision` significant digits, "nan" / "inf" / "-inf" when not finite: the
/// text of the JSON report's value (json_text of json_number).
/// A number of the report: "inf" for +inf (a contact lost: the worst value), "n/a" where
/// nothing could be computed (NaN), in every section alike.
std::string fmt(double v, int precision = 4) {
  if (std::isnan(v)) return "n/a";
  return json_text(json_number(v), precision);
}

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

/// A value of headline h in the report's engineering units (µm, mrad, N, N m).
std::string shown(const Headline& h, double v, int precision = 4) {
  return fmt(h.display_scale * v, precision);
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
  md << "| requirement | condition | met | yield |\n|---|---|---|---|\n";
  for (size_t k = 0; k < q.list.size(); ++k)
    md << "| " << q.list[k].name << " | " << table_cell(q.list[k].condition) << " | " << q.met[k] << "/"
       << q.done << " | "
       << (q.done > 0 ? fmt(static_cast<double>(q.met[k]) / static_cast<double>(q.done)) : "nan") << " |\n";
  md << "| all | every requirement | " << q.all_met << "/" << q.done << " | "
     << (q.done > 0 ? fmt(static_cast<double>(q.all_met) / static_cast<double>(q.done)) : "nan") << " |\n\n";
  md << "A sample meets a requirement when its metric is within the bound; a sample whose simulation did "
        "not complete the DSP meets none.\n\n";
}

} // namespace

std::string report_markdown(const RobustnessReport& r) {
  std::ostringstream md;
  md << "# Robustness report: " << r.study_name << "\n\n";
  md << "Campaign `" << r.file << "`: " << r.samples << " samples (" << r.design << " design, seed " << r.seed
     << ", " << r.mode << ", " << r.side << " box"
     << (r.distribution == "uniform, independent" ? "" : ", " + r.distribution) << "), " << r.done
     << " done, " << r.complete_trajectories << " complete trajectories.\n\n";
  if (!r.requirements.list.empty())
    requirements_markdown(md, r.requirements);
  else
    md << "No verdict: the study states no `[requirements]` (src/requirements/README.md), so the report "
          "describes the campaign without judging it.\n\n";
  study_markdown(md, r);
  md << "## Outcomes\n\n| status | samples |\n|---|---|\n";
  for (int c = 0; c < kNumSimStatus; ++c)
    md << "| " << to_string(static_cast<SimStatus>(c)) << " | " << r.status[static_cast<size_t>(c)] << " |\n";
  const RateEstimate& fr = r.failure_rate;
  const RateEstimate& mr = r.mu_exceedance_rate;
  md << "\nFailure rate " << fmt(fr.estimate) << " (" << fr.k << "/" << fr.n << ", " << 100 * fr.level
     << " % Clopper-Pearson interval [" << fmt(fr.lo) << ", " << fmt(fr.hi) << "]).  ";
  md << "Fraction needing mu > " << fmt(r.mu_limit) << ": " << fmt(mr.estimate) << " (" << mr.k << "/" << mr.n
     << ", interval [" << fmt(mr.lo) << ", " << fmt(mr.hi) << "]).\n\n";
  if (r.worst_case_n == r.done) {
    md << "Probabilistic worst case: with confidence " << 1.0 - r.delta << ", a new parameter set exceeds a "
       << "sampled worst case with probability at most " << fmt(r.epsilon) << " (n = " << r.worst_case_n
       << "; " << r.valid_for_design << ").\n\n";
  } else {
    // Over the complete samples only: the statement is conditional on completing the DSP; the
    // samples that did not are the failure rate above, not exceedances of a finite worst case.
    md << "Probabilistic worst case, conditional on completing the DSP: with confidence " << 1.0 - r.delta
       << ", a new parameter set that completes it exceeds a sampled worst case of the complete samples with "
          "probability at most "
       << fmt(r.epsilon) << " (n = " << r.worst_case_n << " complete of " << r.done << " done; the "
       << r.done - r.worst_case_n << " that did not complete are counted by the failure rate above; "
       << r.valid_for_design << ").\n\n";
  }

  // Two tables, so that every column holds one quantile: the bad tail of a "larger is worse"
  // metric is its 90 / 99 % quantile, of a "low is bad" one its 10 / 1 % quantile.
  md << "## Headline metrics\n\n";
  const auto quantile_cells = [&md](const HeadlineSummary& m) {
    for (const QuantileRow& q : m.quantiles) {
      const Headline& h = *m.headline;
      md << " | " << shown(h, q.value);
      if (q.one_sided == "lower")
        md << " [>= " << shown(h, q.lo, 3) << "]+";
      else if (q.one_sided == "upper")
        md << " [<= " << shown(h, q.hi, 3) << "]+";
      else
        md << " [" << shown(h, q.lo, 3) << ", " << shown(h, q.hi, 3) << "]" << (q.bounded ? "" : "*");
    }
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
      md << "| " << h.name << " | " << h.display_units << " | " << shown(h, m.worst) << worst_where(m)
         << " | " << m.worst_sample.index;
      quantile_cells(m);
      md << " |\n";
    }
  }
  md << "\nIntervals are distribution-free order-statistic intervals at 95 %; + marks the one-sided bound N "
        "supports where it cannot give a two-sided interval at that level (q99 and q1 need N >= ~300), * an "
        "interval that reaches neither.  Values in the units shown (the JSON report is in SI).\n\n";
  md << "| metric | definition |\n|---|---|\n";
  for (const Headline& h : kHeadlines)
    md << "| " << h.name << " | " << table_cell(h.definition) << " |\n";
  md << "\n";

  md << "## Lyapunov conditions (20)-(21) along the trajectories\n\n";
  const LyapunovSummary& ly = r.lyapunov;
  md << "- samples with realized nu_i < 1 for all i: " << ly.nu_below_one << " of " << ly.n << "\n";
  md << "- samples with alpha margin >= 1 for all i: " << ly.alpha_margin_at_least_one << " of " << ly.n
     << "\n";
  const auto worst_of = [&r](const char* name) {
    const HeadlineSummary* m = find_metric(r, name);
    if (m == nullptr || m->n == 0) return std::string("none (no complete trajectory)");
    return fmt(m->worst) + " (sample " + std::to_string(m->worst_sample.index) + ")";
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
  md << "- required mu: median " << fmt(fs.mu_required_median) << ", worst " << fmt(fs.mu_required_worst);
  if (fs.contact_lost > 0)
    md << " (" << fs.contact_lost << " of " << fs.n
       << " complete samples lost contact: mu = inf, as in the headline)";
  md << "\n";
  md << "- centre-of-mass lower bound |F_x|/F_y of the total ground force (no split between the feet needs "
        "less): median "
     << fmt(fs.mu_com_bound_median) << ", worst " << fmt(fs.mu_com_bound_worst) << "\n";
  md << "- required mu above that bound, per sample: median +" << fmt(100.0 * fs.excess_median, 3)
     << " %, worst +" << fmt(100.0 * fs.excess_worst, 3)
     << " % (distribution = \"friction_optimal\" plans the split to meet it"
     << (fs.contact_lost > 0 ? "; samples that lost contact have no ratio" : "") << ")\n\n";

  md << "## Sensitivity (partial rank correlation, top 5 per metric by |PRCC|, as in the figure of "
        "analysis/plot_campaign.py)\n\n| metric | most influential parameters (PRCC) |\n|---|---|\n";
  for (size_t k = 0; k < r.sensitivity.size(); ++k) {
    const Sensitivity& s = r.sensitivity[k];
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
          "| "
          "evaluations |\n|---|---|---|---|---|\n";
    for (const WorstCaseObjective& o : r.search.objectives) {
      int evals = 0;
      for (const WorstCaseRun& run : o.runs)
        evals += run.evaluations;
      std::string corner = "not evaluated";
      if (o.corner_best >= 0 && static_cast<size_t>(o.corner_best) < r.search.corners.size())
        corner = fmt(o.corner_max) + " (" + r.search.corners[static_cast<size_t>(o.corner_best)].label + ")";
      md << "| " << o.name << " | " << fmt(o.sampled_max) << " | " << corner << " | " << fmt(o.searched_max)
         << " | " << evals << " |\n";
    }
    if (r.search.method == "compass")
      md << "\nA compass search over the parameter box from the worst samples (src/campaign/README.md).\n";
    else
      md << "\nThe " << r.search.corners.size()
         << " structured corners (each group m, I, l, d at its lower - or upper + bound) are always "
            "evaluated; then the search over the parameter box ("
         << r.search.method
         << "), started from the worst samples and corners of each objective (src/campaign/README.md).\n";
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

} // namespace bipedmc
