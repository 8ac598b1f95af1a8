#include "synthesis/synthesis_file.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "base/errors.hpp"
#include "exec/atomic_file.hpp"
#include "io/build_attributes.hpp"
#include "io/damage_note.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc::synthesis {

namespace {

constexpr std::size_t kOriginWidth = 200; ///< bytes of a stored origin string

std::vector<std::int64_t> ints(const std::vector<long>& v) {
  return {v.begin(), v.end()};
}

void write_matrix(H5Group& g, const std::string& name, const std::vector<std::vector<double>>& rows,
                  std::size_t cols) {
  std::vector<double> flat;
  flat.reserve(rows.size() * cols);
  for (const auto& r : rows)
    flat.insert(flat.end(), r.begin(), r.end());
  g.write_dataset(name, flat.data(), rows.size(), cols);
}

void write_strings(H5Group& g, const std::string& name, const std::vector<std::string>& rows) {
  H5Dataset d = g.create_fixed_strings(name, rows.size(), kOriginWidth);
  std::vector<std::string> cut;
  for (const std::string& s : rows)
    cut.push_back(s.size() < kOriginWidth ? s : s.substr(0, kOriginWidth - 1));
  d.write_string_rows(0, cut);
}

void write_groups(H5Group root, const CampaignStudy& study, const SynthesisConfig& c,
                  const SynthesisResult& r);

void write_file(const std::string& tmp, const CampaignStudy& study, const SynthesisConfig& c,
                const SynthesisResult& r, const std::function<void(H5Group&)>& extra) {
  H5File f = H5File::create(tmp, H5File::Create::kTruncate);
  write_groups(f.root(), study, c, r);
  if (extra) {
    H5Group root = f.root();
    extra(root);
  }
  f.close();
}

void write_groups(H5Group root, const CampaignStudy& study, const SynthesisConfig& c,
                  const SynthesisResult& r) {
  write_provenance(root, "synthesis", study);
  root.write_string_attribute("objective", c.objective);
  root.write_string_attribute("method", to_string(c.method));
  root.write_int_attribute("complete", r.complete ? 1 : 0);
  root.write_int_attribute("certified", r.certified ? 1 : 0);
  root.write_int_attribute("simulations", r.simulations);
  const std::size_t n = r.variables.size(), R = r.requirements.size();
  {
    H5Group g = root.create_group("variables");
    std::vector<std::string> names;
    std::vector<double> base, lo, hi;
    for (const GainVariable& v : r.variables)
      names.push_back(v.name), base.push_back(v.base), lo.push_back(v.log_lo), hi.push_back(v.log_hi);
    g.write_strings_attribute("names", names);
    g.write_string_attribute("definition", "gain = base exp(y), y in [log_lo, log_hi]");
    g.write_dataset("base", base);
    g.write_dataset("log_lo", lo);
    g.write_dataset("log_hi", hi);
  }
  {
    H5Group g = root.create_group("requirements");
    std::vector<std::string> names, conditions;
    for (const Requirement& q : r.requirements)
      names.push_back(q.name), conditions.push_back(q.condition);
    g.write_strings_attribute("names", names);
    g.write_strings_attribute("conditions", conditions);
    g.write_string_attribute("definition",
                             "constraint = held violation / scale, clamped to +-100 (NaN, inf: 1000)");
    g.write_dataset("scale", r.scales);
  }
  {
    H5Group g = root.create_group("scenarios");
    std::vector<std::vector<double>> values, factors;
    std::vector<std::int64_t> stream, iteration, given, noise_seed;
    std::vector<std::string> origin;
    for (const Scenario& s : r.scenarios) {
      values.emplace_back(s.point.values.begin(), s.point.values.end());
      std::vector<double> f(s.point.factors.begin(), s.point.factors.end());
      for (double& x : f) {
        given.push_back(std::isnan(x) ? 0 : 1);
        if (std::isnan(x)) x = 0.0; // factor_given 0: the study's value (no NaN in a file)
      }
      factors.push_back(f);
      stream.push_back(static_cast<std::int64_t>(s.point.stream));
      noise_seed.push_back(static_cast<std::int64_t>(s.noise_seed));
      iteration.push_back(s.iteration);
      origin.push_back(s.origin);
    }
    g.write_string_attribute(
        "definition",
        "values: the 26 sampled values (relative errors, initial errors); factors: "
        "implementation factors where factor_given is 1 (else the study's); stream: sensing-noise stream "
        "of seed noise_seed (synthesis.seed: the samples, campaign.seed: corners and "
        "found points); "
        "iteration: the adversary that found it (-1: the first set)");
    write_matrix(g, "values", values, kNumSampled);
    write_matrix(g, "factors", factors, kNumFactors);
    g.write_dataset("factor_given", given.data(), r.scenarios.size(), kNumFactors);
    g.write_dataset("stream", stream.data(), stream.size());
    g.write_dataset("noise_seed", noise_seed.data(), noise_seed.size());
    g.write_dataset("iteration", iteration.data(), iteration.size());
    write_strings(g, "origin", origin);
  }
  {
    H5Group g = root.create_group("candidates");
    std::vector<std::int64_t> iteration, violations;
    std::vector<double> objective;
    std::vector<std::vector<double>> y, cons;
    for (const Candidate& k : r.oa.candidates) {
      iteration.push_back(k.iteration), objective.push_back(k.objective), y.push_back(k.x);
      cons.push_back(k.constraints), violations.push_back(k.violations);
    }
    g.write_dataset("violations", violations.data(), violations.size());
    g.write_dataset("iteration", iteration.data(), iteration.size());
    write_matrix(g, "y", y, n);
    g.write_dataset("objective", objective);
    write_matrix(g, "constraints", cons, R);
  }
  {
    H5Group g = root.create_group("iterations");
    std::vector<std::int64_t> scenarios, inner, feasible, added, adversary;
    std::vector<double> objective, maxc;
    std::vector<std::vector<double>> y, worst;
    std::vector<std::string> found_by;
    for (const Iteration& it : r.oa.iterations) {
      scenarios.push_back(it.scenarios), inner.push_back(it.inner_evaluations);
      feasible.push_back(it.feasible_on_set ? 1 : 0), added.push_back(it.adversary.added);
      adversary.push_back(it.adversary.evaluations), objective.push_back(it.objective);
      maxc.push_back(it.max_constraint), y.push_back(it.x), worst.push_back(it.adversary.worst);
      found_by.push_back(it.adversary.found_by);
    }
    g.write_dataset("scenarios", scenarios.data(), scenarios.size());
    g.write_dataset("inner_evaluations", inner.data(), inner.size());
    write_matrix(g, "y", y, n);
    g.write_dataset("objective", objective);
    g.write_dataset("max_constraint", maxc);
    g.write_dataset("feasible_on_set", feasible.data(), feasible.size());
    write_matrix(g, "adversary_worst", worst, R);
    g.write_dataset("added", added.data(), added.size());
    g.write_dataset("adversary_evaluations", adversary.data(), adversary.size());
    write_strings(g, "found_by", found_by);
  }
  if (r.complete) {
    H5Group g = root.create_group("result");
    g.write_dataset("y", r.y);
    g.write_doubles_attribute("Lambda", {r.gains.Lambda.data(), r.gains.Lambda.data() + 3});
    g.write_doubles_attribute("sigma", {r.gains.sigma.data(), r.gains.sigma.data() + 3});
    g.write_doubles_attribute("eta", {r.gains.eta.data(), r.gains.eta.data() + 5});
    g.write_doubles_attribute("epsilon", {r.gains.epsilon.data(), r.gains.epsilon.data() + 3});
    g.write_doubles_attribute("alpha", {r.gains.alpha.data(), r.gains.alpha.data() + 3});
    g.write_double_attribute("alpha_safety", r.gains.alpha_safety);
    g.write_double_attribute("k_min", r.gains.k_min);
    g.write_double_attribute("velocity_filter", r.velocity_filter);
    if (!r.certified) {
      g.write_string_attribute("infeasibility", r.infeasibility.statement);
      g.write_int_attribute("binding_requirement", r.infeasibility.requirement);
      if (std::isfinite(r.infeasibility.needed_limit))
        g.write_double_attribute("needed_limit", r.infeasibility.needed_limit);
    }
    H5Group v = root.create_group("verification");
    const Verification& x = r.verification;
    v.write_string_attribute("definition",
                             "the study's own campaign (campaign.samples of campaign.seed, never seen "
                             "by the synthesis) with the final gains, each requirement as "
                             "bipedmc campaign evaluates it");
    v.write_int_attribute("samples", x.samples);
    v.write_int_attribute("simulations", x.simulations);
    v.write_int_attribute("all_met", x.all_met);
    v.write_ints_attribute("met", ints(x.met));
    v.write_ints_attribute("status", ints(std::vector<long>(x.status.begin(), x.status.end())));
    if (x.has_target) {
      v.write_double_attribute("yield", x.yield.estimate);
      v.write_double_attribute("yield_lo", x.yield.lo);
      v.write_double_attribute("yield_hi", x.yield.hi);
      v.write_double_attribute("yield_target", x.yield.target);
      v.write_string_attribute("verdict", to_string(x.yield.verdict));
    }
    if (x.has_margins) {
      v.write_double_attribute("k_det_parameters", x.k_parameters);
      v.write_int_attribute("k_det_parameters_capped", x.capped_parameters ? 1 : 0);
      v.write_double_attribute("k_det_initial_state", x.k_initial);
      v.write_int_attribute("k_det_initial_state_capped", x.capped_initial ? 1 : 0);
      if (std::isfinite(x.k_control_period))
        v.write_double_attribute("k_det_control_period", x.k_control_period);
      if (std::isfinite(x.k_delay)) v.write_double_attribute("k_det_delay", x.k_delay);
      v.write_string_attribute("margin_headline", x.margin_headline);
    }
  }
}

[[noreturn]] void bad(const std::string& path, const std::string& where, const std::string& what) {
  throw InputError(path + ": " + where + ": " + what);
}

H5Array<double> doubles(const std::string& path, const H5Group& g, const std::string& name, std::size_t rows,
                        std::size_t cols) {
  if (!g.contains(name)) bad(path, g.where() + "/" + name, "missing");
  H5Array<double> a = g.read_doubles(name);
  const bool shape_ok = cols == 0 ? (a.shape.size() == 1 && a.shape[0] == rows)
                                  : (a.shape.size() == 2 && a.shape[0] == rows && a.shape[1] == cols);
  if (!shape_ok) bad(path, g.where() + "/" + name, "has the wrong shape");
  for (double v : a.values)
    if (!std::isfinite(v)) bad(path, g.where() + "/" + name, "holds a value that is not finite");
  return a;
}

H5Array<std::int64_t> integers(const std::string& path, const H5Group& g, const std::string& name,
                               std::size_t rows) {
  if (!g.contains(name)) bad(path, g.where() + "/" + name, "missing");
  H5Array<std::int64_t> a = g.read_ints(name);
  if (a.shape.size() != 1 || a.shape[0] != rows) bad(path, g.where() + "/" + name, "has the wrong shape");
  return a;
}

std::size_t rows_of(const std::string& path, const H5Group& g, const std::string& name) {
  if (!g.contains(name)) bad(path, g.where() + "/" + name, "missing");
  const auto shape = g.open_dataset(name).shape();
  if (shape.size() != 1) bad(path, g.where() + "/" + name, "has the wrong shape");
  return static_cast<std::size_t>(shape[0]);
}

} // namespace

void write_synthesis(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c,
                     const SynthesisResult& r, bool overwrite, const std::function<void(H5Group&)>& extra) {
  write_file_atomically(
      path, [&](const std::string& tmp) { write_file(tmp, study, c, r, extra); }, overwrite);
}

SynthesisResult read_synthesis(const std::string& path, const CampaignStudy& study,
                               const SynthesisConfig& c) {
  H5File f = H5File::open(path);
  note_damage_unchecked(f);
  const H5Group root = f.root();
  if (!root.has_attribute("kind") || root.read_string_attribute("kind") != "synthesis")
    bad(path, "/", "is not a bipedmc synthesis file (root attribute kind)");
  if (!root.has_attribute("study_text") || root.read_string_attribute("study_text") != study.source_text)
    bad(path, "/",
        "was written for another study (root attribute study_text differs): use --force to start anew");
  SynthesisResult r;
  r.variables = gain_variables(study.controller, c);
  r.requirements = requirement_list(study.requirements, study.controller);
  const std::size_t n = r.variables.size(), R = r.requirements.size();
  for (const char* group : {"scenarios", "candidates", "iterations"})
    if (!root.contains(group)) bad(path, std::string("/") + group, "missing");
  {
    const H5Group g = root.open_group("scenarios");
    const std::size_t S = rows_of(path, g, "stream");
    const auto values = doubles(path, g, "values", S, kNumSampled);
    const auto factors = doubles(path, g, "factors", S, kNumFactors);
    const auto stream = integers(path, g, "stream", S);
    if (!g.contains("factor_given")) bad(path, g.where() + "/factor_given", "missing");
    const auto given = g.read_ints("factor_given");
    if (given.shape != std::vector<hsize_t>{S, static_cast<hsize_t>(kNumFactors)})
      bad(path, g.where() + "/factor_given", "has the wrong shape");
    const auto iteration = integers(path, g, "iteration", S);
    const auto noise_seed = integers(path, g, "noise_seed", S);
    if (!g.contains("origin") || g.open_dataset("origin").shape() != std::vector<hsize_t>{S})
      bad(path, g.where() + "/origin", "has the wrong shape");
    const auto origin = g.open_dataset("origin").read_string_rows(0, S);
    for (std::size_t i = 0; i < S; ++i) {
      Scenario s;
      for (int k = 0; k < kNumSampled; ++k)
        s.point.values[static_cast<size_t>(k)] = values(i, static_cast<size_t>(k));
      for (int k = 0; k < kNumFactors; ++k) {
        const double x = factors(i, static_cast<size_t>(k));
        s.point.factors[static_cast<size_t>(k)] =
            given(i, static_cast<size_t>(k)) != 0 ? x : std::numeric_limits<double>::quiet_NaN();
      }
      if (stream.values[i] < 0) bad(path, g.where() + "/stream", "holds a negative stream");
      s.point.stream = static_cast<std::uint64_t>(stream.values[i]);
      s.noise_seed = static_cast<std::uint64_t>(noise_seed.values[i]);
      if (s.noise_seed != study.campaign.seed && s.noise_seed != c.seed)
        bad(path, g.where() + "/noise_seed", "holds a seed that is neither campaign.seed nor synthesis.seed");
      s.iteration = static_cast<int>(iteration.values[i]);
      s.origin = origin[i];
      r.scenarios.push_back(std::move(s));
    }
  }
  const std::size_t I = rows_of(path, root.open_group("iterations"), "scenarios");
  {
    const H5Group g = root.open_group("candidates");
    const std::size_t K = rows_of(path, g, "iteration");
    const auto iteration = integers(path, g, "iteration", K);
    const auto y = doubles(path, g, "y", K, n);
    const auto objective = doubles(path, g, "objective", K, 0);
    const auto cons = doubles(path, g, "constraints", K, R);
    const auto violations = integers(path, g, "violations", K);
    for (std::size_t k = 0; k < K; ++k) {
      Candidate x;
      if (iteration.values[k] < 0 || static_cast<std::size_t>(iteration.values[k]) >= I)
        bad(path, g.where() + "/iteration", "holds an iteration out of range");
      x.iteration = static_cast<int>(iteration.values[k]);
      x.x.assign(y.values.begin() + static_cast<long>(k * n),
                 y.values.begin() + static_cast<long>((k + 1) * n));
      x.objective = objective.values[k];
      x.violations = violations.values[k];
      x.constraints.assign(cons.values.begin() + static_cast<long>(k * R),
                           cons.values.begin() + static_cast<long>((k + 1) * R));
      r.oa.candidates.push_back(std::move(x));
    }
  }
  {
    const H5Group g = root.open_group("iterations");
    const auto scenarios = integers(path, g, "scenarios", I);
    const auto inner = integers(path, g, "inner_evaluations", I);
    const auto y = doubles(path, g, "y", I, n);
    const auto objective = doubles(path, g, "objective", I, 0);
    const auto maxc = doubles(path, g, "max_constraint", I, 0);
    const auto feasible = integers(path, g, "feasible_on_set", I);
    const auto worst = doubles(path, g, "adversary_worst", I, R);
    const auto added = integers(path, g, "added", I);
    const auto adversary = integers(path, g, "adversary_evaluations", I);
    if (!g.contains("found_by") || g.open_dataset("found_by").shape() != std::vector<hsize_t>{I})
      bad(path, g.where() + "/found_by", "has the wrong shape");
    const auto found_by = g.open_dataset("found_by").read_string_rows(0, I);
    for (std::size_t i = 0; i < I; ++i) {
      Iteration it;
      it.iteration = static_cast<int>(i);
      if (scenarios.values[i] < 0 || static_cast<std::size_t>(scenarios.values[i]) > r.scenarios.size())
        bad(path, g.where() + "/scenarios", "holds a count out of range");
      it.scenarios = static_cast<long>(scenarios.values[i]);
      it.inner_evaluations = static_cast<int>(inner.values[i]);
      it.x.assign(y.values.begin() + static_cast<long>(i * n),
                  y.values.begin() + static_cast<long>((i + 1) * n));
      it.objective = objective.values[i];
      it.max_constraint = maxc.values[i];
      it.feasible_on_set = feasible.values[i] != 0;
      it.adversary.worst.assign(worst.values.begin() + static_cast<long>(i * R),
                                worst.values.begin() + static_cast<long>((i + 1) * R));
      it.adversary.added = static_cast<int>(added.values[i]);
      it.adversary.evaluations = adversary.values[i];
      it.adversary.found_by = found_by[i];
      r.oa.iterations.push_back(std::move(it));
    }
  }
  if (!root.has_attribute("simulations")) bad(path, "/", "has no attribute simulations");
  r.simulations = static_cast<long>(root.read_int_attribute("simulations"));
  // A complete file is resumed by running its verification again (nothing else is read of it:
  // the iterations decide the gains), so its simulations are counted once.
  if (root.contains("verification")) {
    const H5Group v = root.open_group("verification");
    if (!v.has_attribute("simulations")) bad(path, "/verification", "has no attribute simulations");
    const long verification = static_cast<long>(v.read_int_attribute("simulations"));
    if (verification < 0 || verification > r.simulations)
      bad(path, "/verification", "attribute simulations is out of range");
    r.simulations -= verification;
  }
  r.complete = false;
  return r;
}

} // namespace bipedmc::synthesis
