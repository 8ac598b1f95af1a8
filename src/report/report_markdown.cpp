#include "report/report_markdown.hpp"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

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
  if (!r.requirements.list.empty()) requirements_markdown(md, r.requirements);
  md << "| status | samples |\n|---|---|\n";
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

  md << "## Headline metrics\n\n| metric | unit | worst | sample | q50 [CI] | q90 [CI] | q99 [CI] "
        "|\n|---|---|---|---|---|---|---|\n";
  for (const HeadlineSummary& m : r.metrics) {
    if (m.n == 0) continue;
    const Headline& h = *m.headline;
    md << "| " << h.name << (h.larger_is_worse ? "" : " (low is bad)") << " | " << h.units << " | "
       << fmt(m.worst) << " | " << m.worst_sample.index;
    for (const QuantileRow& q : m.quantiles) {
      md << " | " << fmt(q.value);
      if (q.one_sided == "lower")
        md << " [>= " << fmt(q.lo, 3) << "]+";
      else if (q.one_sided == "upper")
        md << " [<= " << fmt(q.hi, 3) << "]+";
      else
        md << " [" << fmt(q.lo, 3) << ", " << fmt(q.hi, 3) << "]" << (q.bounded ? "" : "*");
    }
    md << " |\n";
  }
  md << "\nQuantiles of the bad tail (for \"low is bad\" metrics the 50/10/1 % quantiles); intervals are "
        "distribution-free"
        " order-statistic intervals at 95 %; + marks the one-sided bound N supports where it cannot give a "
        "two-sided interval at that level (q99 needs N >= ~300), * an interval that reaches neither.\n\n";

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

  md << "## Sensitivity (partial rank correlation, top 5 per metric)\n\n| metric | most influential "
        "parameters (PRCC) |\n|---|---|\n";
  for (size_t k = 0; k < r.sensitivity.size(); ++k) {
    const Sensitivity& s = r.sensitivity[k];
    if (!s.computed) continue;
    md << "| " << kHeadlines[k].name << " |";
    int shown = 0;
    for (int c : s.ranking) {
      if (shown++ == 5) break;
      const auto at = static_cast<size_t>(std::find(s.coords.begin(), s.coords.end(), c) - s.coords.begin());
      md << " " << kSampledNames[static_cast<size_t>(c)] << " (" << fmt(s.prcc[at], 2) << ")";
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
            "evaluated; then "
         << r.search.method
         << " over the parameter box from the worst samples and corners of each objective "
            "(src/campaign/README.md).\n";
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
