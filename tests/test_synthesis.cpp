// Robust synthesis (src/synthesis/README.md): the outer-approximation solver on semi-infinite
// programs with known solutions, and the biped's synthesis: its cuts, its certificate, its
// determinism (threads, resume) and its refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/worst_case_search.hpp"
#include "config/study_config.hpp"
#include "io/study_file.hpp"
#include "margin/margin.hpp"
#include "synthesis/box_scale_front.hpp"
#include "synthesis/box_scale_front_file.hpp"
#include "synthesis/joint_adversary.hpp"
#include "synthesis/outer_approximation.hpp"
#include "synthesis/robust_synthesis.hpp"
#include "synthesis/structure_choices.hpp"
#include "synthesis/structure_choices_file.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc {
namespace {

using synthesis::AdversaryOutcome;
using synthesis::Evaluation;

const double kPi = std::acos(-1.0);

// ---------------------------------------------------------------------------------------------
// Generic semi-infinite programs

/// min x subject to x >= sin t for every t in [0, pi]: x* = 1 (at t = pi / 2).
class SineProblem final : public synthesis::SemiInfiniteProblem {
public:
  explicit SineProblem(std::vector<double> start) : t_(std::move(start)) {}
  int dimension() const override { return 1; }
  int num_constraints() const override { return 1; }
  std::vector<double> lower() const override { return {-2.0}; }
  std::vector<double> upper() const override { return {2.0}; }
  long scenarios() const override { return static_cast<long>(t_.size()); }
  Evaluation evaluate(const std::vector<double>& x) override {
    Evaluation e{x[0], {}};
    for (double t : t_)
      e.constraints.push_back(std::sin(t) - x[0]);
    return e;
  }
  AdversaryOutcome adversary(const std::vector<double>& x) override {
    double best = 0.0;
    int evaluations = 0;
    const std::vector<double> t =
        nlopt_maximise([&](const std::vector<double>& s) { return std::sin(s[0]) - x[0]; }, {0.0}, {kPi},
                       {0.1}, 200, best, evaluations);
    AdversaryOutcome a;
    a.worst = {best};
    a.evaluations = evaluations;
    if (best > 0.0) {
      t_.push_back(t[0]);
      a.added = 1;
      a.found_by = "t = " + std::to_string(t[0]);
    }
    return a;
  }
  const std::vector<double>& points() const { return t_; }

private:
  std::vector<double> t_;
};

TEST(OuterApproximation, MinXAboveSineIsOne) {
  SineProblem p({0.0, kPi});
  synthesis::Options o;
  o.inner_evaluations = 200;
  o.constraint_margin = 1e-7;
  o.xtol_rel = 1e-10;
  const synthesis::Result r = synthesis::solve(p, {-1.5}, o);
  ASSERT_TRUE(r.certified);
  EXPECT_NEAR(r.last()->x[0], 1.0, 1e-5);
  EXPECT_GE(r.last()->x[0], 1.0); // feasible: never below the supremum
  ASSERT_GE(r.iterations.size(), 2u);
  EXPECT_EQ(r.iterations[0].adversary.added, 1); // the cut at t = pi / 2
  EXPECT_NEAR(p.points()[2], kPi / 2.0, 1e-3);
  EXPECT_EQ(r.iterations.back().adversary.added, 0);
}

TEST(OuterApproximation, StopsAtOnceWhenTheStartPasses) {
  SineProblem p({kPi / 2.0}); // the binding scenario is in the first set
  synthesis::Options o;
  o.constraint_margin = 1e-7;
  o.xtol_rel = 1e-10;
  const synthesis::Result r = synthesis::solve(p, {1.5}, o);
  ASSERT_TRUE(r.certified);
  EXPECT_EQ(r.iterations.size(), 1u);
  EXPECT_EQ(r.iterations[0].adversary.added, 0);
  EXPECT_EQ(p.points().size(), 1u);
  EXPECT_NEAR(r.last()->x[0], 1.0, 1e-5);
}

/// A tilted double well, min (x^2 - 1)^2 + x / 5 on [-2, 2] under x <= 1.5 for the one scenario
/// (never binding): the global minimum near x = -1.02, a local one near x = 0.97.
class DoubleWell final : public synthesis::SemiInfiniteProblem {
public:
  int dimension() const override { return 1; }
  int num_constraints() const override { return 1; }
  std::vector<double> lower() const override { return {-2.0}; }
  std::vector<double> upper() const override { return {2.0}; }
  long scenarios() const override { return 1; }
  Evaluation evaluate(const std::vector<double>& x) override {
    const double q = x[0] * x[0] - 1.0;
    return Evaluation{q * q + x[0] / 5.0, {x[0] - 1.5}};
  }
  AdversaryOutcome adversary(const std::vector<double>&) override {
    AdversaryOutcome a;
    a.worst = {-1.0}; // nothing to add: certified at once
    return a;
  }
};

TEST(OuterApproximation, SeveralInnerStartsFindTheGlobalMinimumOneStartMisses) {
  synthesis::Options o;
  o.inner_evaluations = 200;
  o.xtol_rel = 1e-10;
  DoubleWell p;
  const synthesis::Result one = synthesis::solve(p, {1.0}, o);
  ASSERT_TRUE(one.certified);
  EXPECT_GT(one.last()->x[0], 0.5); // from x = 1 a local method stays in the right-hand well
  o.inner_starts = 4;
  const synthesis::Result four = synthesis::solve(p, {1.0}, o);
  ASSERT_TRUE(four.certified);
  EXPECT_NEAR(four.last()->x[0], -1.0245, 1e-3); // d/dx: 4x(x^2 - 1) + 1/5 = 0
  EXPECT_LT(four.last()->objective, one.last()->objective);
  EXPECT_GT(four.iterations[0].inner_evaluations, one.iterations[0].inner_evaluations);
  // The starts: inside the bounds, spread, a function of (seed, iteration, s) only.
  const std::vector<double> lo = {-2.0, 0.0}, hi = {2.0, 1.0};
  for (int s = 1; s < 8; ++s) {
    const auto a = synthesis::inner_start_point(lo, hi, 1, 0, s);
    EXPECT_EQ(a, synthesis::inner_start_point(lo, hi, 1, 0, s));
    EXPECT_NE(a, synthesis::inner_start_point(lo, hi, 1, 1, s));
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_GE(a[i], lo[i]);
      EXPECT_LT(a[i], hi[i]);
    }
  }
}

/// The minimax (Chebyshev) fit of f(t) = t^3 on [-1, 1] by c0 + c1 t + c2 t^2: variables
/// (c0, c1, c2, z), min z subject to +-(f(t) - p(t)) <= z.  The answer is p = 3 t / 4 (t^3 minus
/// T_3 / 4), z = 1/4, equioscillating at t = -1, -1/2, 1/2, 1.
class ChebyshevProblem final : public synthesis::SemiInfiniteProblem {
public:
  int dimension() const override { return 4; }
  int num_constraints() const override { return 2; }
  std::vector<double> lower() const override { return {-2, -2, -2, 0}; }
  std::vector<double> upper() const override { return {2, 2, 2, 2}; }
  long scenarios() const override { return static_cast<long>(t_.size()); }
  static double error(const std::vector<double>& x, double t) {
    return t * t * t - (x[0] + x[1] * t + x[2] * t * t);
  }
  Evaluation evaluate(const std::vector<double>& x) override {
    Evaluation e{x[3], {}};
    for (double t : t_) {
      e.constraints.push_back(error(x, t) - x[3]);
      e.constraints.push_back(-error(x, t) - x[3]);
    }
    return e;
  }
  AdversaryOutcome adversary(const std::vector<double>& x) override {
    AdversaryOutcome a;
    a.worst = {-1e300, -1e300};
    for (int sign = 0; sign < 2; ++sign) {
      double best = 0.0;
      int evaluations = 0;
      const double s = sign == 0 ? 1.0 : -1.0;
      const std::vector<double> t =
          nlopt_maximise([&](const std::vector<double>& v) { return s * error(x, v[0]) - x[3]; }, {-1.0},
                         {1.0}, {0.0}, 300, best, evaluations);
      a.worst[static_cast<size_t>(sign)] = best;
      a.evaluations += evaluations;
      if (best > 0.0) t_.push_back(t[0]), ++a.added;
    }
    return a;
  }

private:
  std::vector<double> t_ = {-1.0, 0.0, 1.0};
};

TEST(OuterApproximation, ChebyshevFitEquioscillates) {
  ChebyshevProblem p;
  synthesis::Options o;
  o.inner_evaluations = 2000;
  o.max_iterations = 30;
  o.constraint_margin = 1e-6;
  o.xtol_rel = 1e-12;
  const synthesis::Result r = synthesis::solve(p, {0.0, 0.0, 0.0, 1.0}, o);
  ASSERT_TRUE(r.certified) << r.iterations.size() << " iterations";
  const std::vector<double>& x = r.last()->x;
  EXPECT_NEAR(x[3], 0.25, 1e-4);
  EXPECT_NEAR(x[0], 0.0, 1e-3);
  EXPECT_NEAR(x[1], 0.75, 1e-3);
  EXPECT_NEAR(x[2], 0.0, 1e-3);
  // Equioscillation: the error alternates in sign at -1, -1/2, 1/2, 1 with |error| = z.
  const double ts[] = {-1.0, -0.5, 0.5, 1.0};
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(ChebyshevProblem::error(x, ts[k]), (k % 2 == 0 ? -0.25 : 0.25), 2e-3) << "t = " << ts[k];
}

TEST(OuterApproximation, SelectsTheLeastInfeasibleWhenNothingIsFeasible) {
  std::vector<synthesis::Candidate> c(3);
  c[0].objective = 0.0, c[0].constraints = {3.0};
  c[1].objective = 5.0, c[1].constraints = {1.0};
  c[2].objective = 1.0, c[2].constraints = {1.0};
  EXPECT_EQ(synthesis::select_candidate(c, 0, 0.0), 2u); // fewest violation, then objective
  c[0].constraints = {-0.5};
  EXPECT_EQ(synthesis::select_candidate(c, 0, 0.0), 0u); // feasible beats infeasible
  EXPECT_EQ(synthesis::select_candidate(c, 0, 1.0), 0u); // none feasible by the margin: the least violating
}

// ---------------------------------------------------------------------------------------------
// The biped

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// studies/paper_margin.toml with small budgets and `synthesis` as its [synthesis] section.
StudyConfig small_study(const std::string& synthesis, const std::string& requirements_extra = "") {
  std::string text = file_text(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper_margin.toml");
  const auto at = [&](const std::string& key, const std::string& value) {
    const auto p = text.find("\n" + key + " = ");
    EXPECT_NE(p, std::string::npos) << key;
    const auto e = text.find('\n', p + 1);
    text.replace(p + 1, e - p - 1, key + " = " + value);
  };
  at("samples", "24"); // the campaign's (first "samples = " in the file)
  at("evaluations", "40");
  text += requirements_extra;
  text += "\n[synthesis]\n" + synthesis;
  StudyConfig s = parse_study(text, "small_synthesis.toml");
  s.source_path = "small_synthesis.toml";
  return s;
}

const char* kSmall =
    "eta_scale = [0.25, 4]\nlambda_scale = [0.5, 2]\ninner_evaluations = 30\niterations = 4\n"
    "samples = 4\nverify_margins = false\n";

synthesis::SynthesisResult
run(const StudyConfig& s, int threads,
    const std::function<void(const synthesis::SynthesisResult&)>& checkpoint = nullptr,
    const synthesis::SynthesisResult* resume = nullptr) {
  synthesis::SynthesisOptions o;
  o.threads = threads;
  o.progress = false;
  o.checkpoint = checkpoint;
  return synthesis::synthesize(s, s.synthesis, s.margin, o, resume);
}

void expect_same(const synthesis::SynthesisResult& a, const synthesis::SynthesisResult& b) {
  ASSERT_EQ(a.oa.candidates.size(), b.oa.candidates.size());
  for (size_t k = 0; k < a.oa.candidates.size(); ++k) {
    EXPECT_EQ(a.oa.candidates[k].x, b.oa.candidates[k].x) << k;
    EXPECT_EQ(a.oa.candidates[k].objective, b.oa.candidates[k].objective) << k;
    EXPECT_EQ(a.oa.candidates[k].constraints, b.oa.candidates[k].constraints) << k;
  }
  ASSERT_EQ(a.scenarios.size(), b.scenarios.size());
  for (size_t k = 0; k < a.scenarios.size(); ++k) {
    EXPECT_EQ(a.scenarios[k].point.values, b.scenarios[k].point.values);
    EXPECT_EQ(a.scenarios[k].origin, b.scenarios[k].origin);
  }
  ASSERT_EQ(a.oa.iterations.size(), b.oa.iterations.size());
  for (size_t k = 0; k < a.oa.iterations.size(); ++k)
    EXPECT_EQ(a.oa.iterations[k].adversary.worst, b.oa.iterations[k].adversary.worst);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.certified, b.certified);
  EXPECT_EQ(a.simulations, b.simulations);
  EXPECT_EQ(a.verification.all_met, b.verification.all_met);
}

TEST(SynthesisBiped, StopsAtOnceWhenTheStudysGainsPass) {
  // mu_available 0.6: the paper's gains meet every requirement at the worst case found.
  StudyConfig s = small_study(kSmall);
  s.requirements.mu_available = 0.6;
  const auto r = run(s, 2);
  ASSERT_TRUE(r.certified);
  ASSERT_EQ(r.oa.iterations.size(), 1u);
  EXPECT_EQ(r.oa.iterations[0].adversary.added, 0);
  EXPECT_EQ(r.scenarios.size(), 16u + 4u); // corners + samples: nothing added
  for (double y : r.y)
    EXPECT_EQ(y, 0.0); // the study's own gains: no change is the least change
}

TEST(SynthesisBiped, AddsTheViolatorsItFindsAndCertifiesAgainstAFreshSearch) {
  // mu_available 0.33 binds on corners of the paper's box at the paper's gains.
  StudyConfig s = small_study(kSmall);
  s.requirements.mu_available = 0.33;
  const auto r = run(s, 2);
  ASSERT_GE(r.oa.iterations.size(), 1u);
  const auto& first = r.oa.iterations[0];
  EXPECT_FALSE(first.adversary.certified());
  ASSERT_GT(first.adversary.added, 0);
  // Every added scenario of iteration 0 violates a requirement at iteration 0's gains, and the
  // next inner step's solution meets it on the set.
  const std::vector<Requirement> reqs0 =
      requirement_list(s.requirements, synthesis::apply_gains(s.controller, r.variables, first.x));
  CampaignStudy s0 = s;
  s0.controller = synthesis::apply_gains(s.controller, r.variables, first.x);
  int added = 0;
  for (const auto& sc : r.scenarios) {
    if (sc.iteration != 0) continue;
    ++added;
    const auto e = evaluate_point(s0, sc.point);
    const auto g = synthesis::scenario_constraints(reqs0, r.scales, e.held);
    EXPECT_GT(*std::max_element(g.begin(), g.end()), 0.0) << sc.origin;
  }
  EXPECT_EQ(added, first.adversary.added);
  if (r.oa.iterations.size() > 1 && r.oa.iterations[1].feasible_on_set) {
    EXPECT_LE(r.oa.iterations[1].max_constraint, -s.synthesis.constraint_margin);
  }
  if (r.certified) {
    // The certificate is the search's: a fresh deterministic level at the final gains passes.
    CampaignStudy sf = s;
    sf.controller = r.gains;
    margin::MarginOptions mo;
    mo.threads = 2;
    mo.progress = false;
    const auto L = margin::deterministic_level(sf, s.margin, mo, s.uncertainty, false, 1.0);
    EXPECT_TRUE(L.pass) << L.found_by;
    EXPECT_TRUE(L.violators.empty());
  } else {
    EXPECT_GE(r.infeasibility.requirement, 0);
    EXPECT_FALSE(r.infeasibility.statement.empty());
  }
}

TEST(SynthesisBiped, OneThreadEqualsTwo) {
  StudyConfig s = small_study(kSmall);
  s.requirements.mu_available = 0.33;
  expect_same(run(s, 1), run(s, 2));
}

TEST(SynthesisBiped, ResumedEqualsUninterrupted) {
  StudyConfig s = small_study(kSmall);
  s.requirements.mu_available = 0.33;
  std::vector<synthesis::SynthesisResult> states;
  const auto whole = run(s, 2, [&](const synthesis::SynthesisResult& x) { states.push_back(x); });
  ASSERT_GE(states.size(), 2u) << "needs at least two iterations to interrupt between them";
  // The checkpoint after iteration 0, through the file, resumed.
  const std::string path = (std::filesystem::temp_directory_path() / "bipedmc_synthesis_resume.h5").string();
  synthesis::write_synthesis(path, s, s.synthesis, states.front(), true);
  const auto read = synthesis::read_synthesis(path, s, s.synthesis);
  EXPECT_EQ(read.oa.iterations.size(), 1u);
  const auto resumed = run(s, 1, nullptr, &read);
  expect_same(whole, resumed);
  // The complete file reads back as the same state.
  synthesis::write_synthesis(path, s, s.synthesis, whole, true);
  const auto again = synthesis::read_synthesis(path, s, s.synthesis);
  EXPECT_EQ(again.oa.candidates.size(), whole.oa.candidates.size());
  EXPECT_EQ(again.scenarios.size(), whole.scenarios.size());
  // Resuming a complete file verifies again and ends as the file: nothing counted twice.
  expect_same(whole, run(s, 2, nullptr, &again));
  // A file of another study is refused, naming the file.
  StudyConfig other = s;
  other.source_text += "\n# changed\n";
  try {
    synthesis::read_synthesis(path, other, other.synthesis);
    FAIL() << "another study's file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("another study"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

/// The refusal of `synthesis` (a [synthesis] body) on the small study: the key it names.
std::string refusal_key(const std::string& synthesis_section, bool drop_requirements = false) {
  try {
    std::string extra;
    StudyConfig s = small_study(synthesis_section);
    if (drop_requirements) s.requirements = RequirementsConfig{};
    synthesis::validate_synthesis(s, s.synthesis);
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("small_synthesis.toml"), std::string::npos) << e.what();
    return e.key();
  }
  return "";
}

TEST(SynthesisBiped, BadInputNamesTheKey) {
  EXPECT_EQ(refusal_key("eta_scale = [4, 0.25]\n"), "synthesis.eta_scale");    // inverted
  EXPECT_EQ(refusal_key("eta_scale = []\n"), "synthesis.eta_scale");           // empty
  EXPECT_EQ(refusal_key("eta_scale = [0, 2]\n"), "synthesis.eta_scale");       // not positive
  EXPECT_EQ(refusal_key("eta_scale = 1\n"), "synthesis");                      // nothing varied
  EXPECT_EQ(refusal_key("alpha_scale = [0.5, 2]\n"), "synthesis.alpha_scale"); // fixed by (21) and bounded
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nseed = 20261213\n"), "synthesis.seed"); // = campaign.seed
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nalpha_safety_scale = [0.5, 2]\n"),
            "synthesis.alpha_safety_scale");
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\n", true), "requirements"); // no [requirements]
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nmethod = \"simplex\"\n"), "synthesis.method");
  // The robustness objective needs a range of box scales to maximise over.
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nobjective = \"box_scale\"\n"), "synthesis.box_scale");
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nobjective = \"box_scale\"\nbox_scale = 1.2\n"),
            "synthesis.box_scale");
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nbox_scale = [0, 2]\n"), "synthesis.box_scale");
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\nbox_scale = [0.5, 2]\nbox_scale_points = 1\n"),
            "synthesis.box_scale_points");
}

// ---------------------------------------------------------------------------------------------
// The joint adversary: parameters, initial state and implementation factors at once

TEST(SynthesisJoint, CoordinatesAndPointsOfTheBox) {
  StudyConfig s = small_study(kSmall); // the paper's one-sided box, every link: 20 parameters
  EXPECT_FALSE(synthesis::joint_search_applies(s.uncertainty));
  s.uncertainty.p_error_bound << 1e-3, 0.0, 2e-3;
  s.uncertainty.factors.range[kFactorGroundMu] = {0.3, 0.6};
  ASSERT_TRUE(synthesis::joint_search_applies(s.uncertainty));
  const auto c = synthesis::joint_coordinates(s.uncertainty);
  ASSERT_EQ(c.size(), 20u + 2u + 1u);
  EXPECT_EQ(c[0].lo, 0.0); // one-sided: [0, E]
  EXPECT_EQ(c[0].hi, s.uncertainty.bound.m[0]);
  EXPECT_EQ(c[20].index, kNumSampledParams); // x_h's initial error, [-b, b]
  EXPECT_EQ(c[20].lo, -1e-3);
  EXPECT_EQ(c[21].index, kNumSampledParams + 2);
  EXPECT_EQ(c[22].index, kNumSampled + kFactorGroundMu);
  std::vector<double> x(c.size(), 0.0);
  x[0] = 0.1, x[20] = -5e-4, x[21] = 1.0 /* beyond the bound: clamped */, x[22] = 1.0;
  const Point p = synthesis::joint_point(s.uncertainty, c, x);
  EXPECT_EQ(p.values[0], 0.1);
  EXPECT_EQ(p.values[kNumSampledParams], -5e-4);
  EXPECT_EQ(p.values[kNumSampledParams + 2], 2e-3);
  EXPECT_EQ(p.factors[kFactorGroundMu], 0.6);
  EXPECT_TRUE(std::isnan(p.factors[kFactorControlRate])); // not varied: the study's
  EXPECT_EQ(p.stream, 0u);
}

TEST(SynthesisJoint, ItsViolatorsViolateAndItDoesNotDependOnTheThreads) {
  StudyConfig s = small_study(kSmall);
  s.requirements.mu_available = 0.3; // binds in the paper's box at the paper's gains
  s.uncertainty.p_error_bound << 1e-3, 1e-3, 2e-3;
  const std::vector<Requirement> reqs = requirement_list(s.requirements, s.controller);
  std::vector<double> scales;
  for (const Requirement& q : reqs)
    scales.push_back(std::isfinite(q.limit) && q.limit != 0.0 ? std::abs(q.limit) : 1.0);
  const auto upper = structured_corner(s.uncertainty, kNumStructuredCorners - 1); // all upper
  // 23 coordinates: BOBYQA's first model alone needs 2 n + 1 = 47 points.
  const auto a = synthesis::joint_search(s, reqs, scales, upper, 120, 2);
  const auto b = synthesis::joint_search(s, reqs, scales, upper, 120, 1);
  EXPECT_EQ(a.worst, b.worst);
  EXPECT_EQ(a.evaluations, b.evaluations);
  ASSERT_EQ(a.violators.size(), b.violators.size());
  ASSERT_FALSE(a.violators.empty()) << "mu_available 0.33 binds in the box; worst "
                                    << ::testing::PrintToString(a.worst);
  ASSERT_EQ(a.where.size(), a.violators.size());
  for (size_t i = 0; i < a.violators.size(); ++i) {
    EXPECT_EQ(a.violators[i].values, b.violators[i].values);
    const auto e = evaluate_point(s, a.violators[i]);
    const auto g = synthesis::scenario_constraints(reqs, scales, e.held);
    EXPECT_GT(*std::max_element(g.begin(), g.end()), 0.0) << a.where[i];
    EXPECT_NE(a.where[i].find("joint search of "), std::string::npos);
  }
}

TEST(SynthesisJoint, TheAdversaryAddsTheJointSearchsViolatorsAndEachViolates) {
  StudyConfig s = small_study(kSmall);
  s.synthesis.iterations = 1;
  s.requirements.mu_available = 0.3;
  s.uncertainty.p_error_bound << 1e-3, 1e-3, 2e-3;
  s.margin.evaluations = 120;
  const auto r = run(s, 2);
  ASSERT_EQ(r.oa.iterations.size(), 1u);
  const auto& first = r.oa.iterations[0];
  CampaignStudy s0 = s;
  s0.controller = synthesis::apply_gains(s.controller, r.variables, first.x);
  const std::vector<Requirement> reqs0 = requirement_list(s.requirements, s0.controller);
  int joint = 0;
  for (const auto& sc : r.scenarios) {
    if (sc.iteration != 0) continue;
    joint += sc.origin.rfind("joint search of ", 0) == 0 ? 1 : 0;
    const auto g = synthesis::scenario_constraints(reqs0, r.scales, evaluate_point(s0, sc.point).held);
    EXPECT_GT(*std::max_element(g.begin(), g.end()), 0.0) << sc.origin;
  }
  EXPECT_GT(joint, 0);
  // Off, the adversary adds none of them.
  s.synthesis.joint_search = false;
  const auto off = run(s, 2);
  for (const auto& sc : off.scenarios)
    EXPECT_NE(sc.origin.rfind("joint search of ", 0), 0u) << sc.origin;
  EXPECT_LT(off.simulations, r.simulations);
}

TEST(SynthesisJoint, WithRandomSensingNoiseTheAdversaryTriesFreshStreams) {
  StudyConfig s = small_study(kSmall);
  s.synthesis.iterations = 1;
  s.requirements.mu_available = 0.3;
  s.implementation.control_rate = 1000.0;
  s.implementation.noise_theta = Vec5::Constant(1e-4); // rad
  const auto r = run(s, 2);
  ASSERT_EQ(r.oa.iterations.size(), 1u);
  CampaignStudy s0 = s;
  s0.controller = synthesis::apply_gains(s.controller, r.variables, r.oa.iterations[0].x);
  CampaignStudy tuning = s0; // the streams are synthesis.seed's, never the verification's
  tuning.campaign.seed = s.synthesis.seed;
  const std::vector<Requirement> reqs0 = requirement_list(s.requirements, s0.controller);
  int noise = 0;
  for (const auto& sc : r.scenarios) {
    if (sc.origin.rfind("noise stream ", 0) != 0) continue;
    ++noise;
    EXPECT_EQ(sc.noise_seed, s.synthesis.seed);
    EXPECT_GE(sc.point.stream, static_cast<std::uint64_t>(s.synthesis.samples)); // not a sample's stream
    const auto g = synthesis::scenario_constraints(reqs0, r.scales, evaluate_point(tuning, sc.point).held);
    EXPECT_GT(*std::max_element(g.begin(), g.end()), 0.0) << sc.origin;
  }
  EXPECT_GT(noise, 0);
  s.synthesis.adversary_noise_streams = 0;
  for (const auto& sc : run(s, 2).scenarios)
    EXPECT_NE(sc.origin.rfind("noise stream ", 0), 0u) << sc.origin;
}

// ---------------------------------------------------------------------------------------------
// Structural choices: the torque distribution and the integral's start

TEST(SynthesisStructures, TheRuleRanksCertifiedByJAndFailingByHowBadly) {
  auto run = [](bool certified, double j, int violated, double violation) {
    synthesis::StructureRun r;
    r.certified = certified, r.objective = j, r.violated = violated, r.violation = violation;
    return r;
  };
  EXPECT_EQ(synthesis::choose_structure(
                {run(false, 0.0, 1, 0.1), run(true, 2.0, 0, -0.1), run(true, 1.0, 0, -0.2)}),
            2);
  EXPECT_EQ(synthesis::choose_structure(
                {run(false, 0.0, 2, 0.1), run(false, 5.0, 1, 3.0), run(false, 1.0, 1, 0.5)}),
            2);
  EXPECT_EQ(synthesis::choose_structure({run(true, 1.0, 0, -0.1), run(true, 1.0, 0, -0.3)}),
            0); // first of equals
}

TEST(SynthesisStructures, EachRunIsThePlainSynthesisOfItsStructureAndResumesToTheSame) {
  StudyConfig s =
      small_study(std::string(kSmall) + "distribution = [\"pseudo_inverse\", \"friction_optimal\"]\n");
  s.requirements.mu_available = 0.33;
  const auto all = synthesis::structures(s, s.synthesis);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].distribution, TorqueDistribution::kPseudoInverse);
  EXPECT_EQ(all[1].distribution, TorqueDistribution::kFrictionOptimal);
  EXPECT_EQ(all[1].integral_start, s.controller.integral_start); // not listed: the study's
  synthesis::SynthesisOptions o;
  o.threads = 2;
  o.progress = false;
  std::vector<synthesis::StructureSet> states;
  const auto whole = synthesis::synthesize_structures(
      s, s.synthesis, s.margin, o,
      [&](const synthesis::StructureSet& x, const synthesis::SynthesisResult&) { states.push_back(x); });
  ASSERT_EQ(whole.set.runs.size(), 2u);
  StudyConfig one = s;
  one.synthesis.distributions.clear();
  synthesis::SynthesisOptions po = o;
  po.verify = false;
  for (size_t k = 0; k < all.size(); ++k) {
    StudyConfig sk = one;
    sk.controller.distribution = all[k].distribution;
    const auto plain = synthesis::synthesize(sk, sk.synthesis, sk.margin, po);
    EXPECT_EQ(whole.set.runs[k].y, plain.y) << k;
    EXPECT_EQ(whole.set.runs[k].certified, plain.certified) << k;
  }
  const int chosen = whole.set.chosen;
  ASSERT_EQ(chosen, synthesis::choose_structure(whole.set.runs));
  EXPECT_EQ(whole.result.y, whole.set.runs[static_cast<size_t>(chosen)].y);
  EXPECT_EQ(whole.result.gains.distribution, all[static_cast<size_t>(chosen)].distribution);
  EXPECT_EQ(whole.result.verification.samples, s.campaign.samples);
  // Through the file after the first run, resumed: the same runs and the same result.
  const std::string path = (std::filesystem::temp_directory_path() / "bipedmc_structures_resume.h5").string();
  synthesis::SynthesisResult root = whole.result;
  root.complete = false;
  synthesis::write_synthesis(path, s, s.synthesis, root, true, [&](H5Group& g) {
    synthesis::write_structures(g, states[0], root.variables.size());
  });
  const synthesis::StructureSet read = synthesis::read_structures(path, s, s.synthesis);
  ASSERT_EQ(read.runs.size(), 1u);
  EXPECT_EQ(read.runs[0].y, whole.set.runs[0].y);
  EXPECT_EQ(read.runs[0].structure.distribution, TorqueDistribution::kPseudoInverse);
  const auto resumed = synthesis::synthesize_structures(s, s.synthesis, s.margin, o, nullptr, &read);
  ASSERT_EQ(resumed.set.runs.size(), 2u);
  EXPECT_EQ(resumed.set.runs[1].y, whole.set.runs[1].y);
  EXPECT_EQ(resumed.set.chosen, chosen);
  expect_same(resumed.result, whole.result);
  std::filesystem::remove(path);
  // Refusals name the key: an unknown structure, structures with a box-scale front.
  EXPECT_EQ(refusal_key("eta_scale = [0.5, 2]\ndistribution = [\"magic\"]\n"), "synthesis.distribution");
  EXPECT_EQ(
      refusal_key("eta_scale = [0.5, 2]\nintegral_start = [\"zero\", \"sliding\"]\nbox_scale = [1, 2]\n"),
      "synthesis.integral_start");
}

// ---------------------------------------------------------------------------------------------
// The box-scale front and the robustness objective

TEST(SynthesisFront, GridParetoAndScaledBoxHaveTheirKnownValues) {
  SynthesisConfig c;
  c.box_scale_lo = 0.5;
  c.box_scale_hi = 1.5;
  c.box_scale_points = 3;
  EXPECT_EQ(synthesis::front_grid(c), (std::vector<double>{0.5, 1.0, 1.5}));
  c.box_scale_points = 7;
  const auto g = synthesis::front_grid(c);
  ASSERT_EQ(g.size(), 7u);
  EXPECT_EQ(g.front(), 0.5);
  EXPECT_EQ(g.back(), 1.5); // exact ends
  c.box_scale_lo = c.box_scale_hi = 1.25;
  EXPECT_EQ(synthesis::front_grid(c), (std::vector<double>{1.25}));
  EXPECT_TRUE(synthesis::front_requested(c));
  c.box_scale_lo = c.box_scale_hi = 1.0;
  EXPECT_FALSE(synthesis::front_requested(c));
  c.objective = "box_scale";
  EXPECT_TRUE(synthesis::front_requested(c));
  // Pareto: certified and not dominated in (larger k, smaller J).
  auto pt = [](double k, bool certified, double j) {
    synthesis::FrontPoint p;
    p.k = k, p.certified = certified, p.objective = j;
    return p;
  };
  const std::vector<synthesis::FrontPoint> p = {pt(0.5, true, 0.0), pt(1.0, true, 0.1), pt(0.8, true, 0.3),
                                                pt(1.5, false, 0.0), pt(1.2, true, 0.1)};
  EXPECT_EQ(synthesis::front_pareto(p), (std::vector<char>{1, 0, 0, 0, 1}));
  // The scaled box: every parameter bound times k, the initial-state box kept.
  StudyConfig s = small_study(kSmall);
  s.uncertainty.p_error_bound << 1e-3, 1e-3, 2e-3;
  const CampaignStudy sk = synthesis::study_at_box_scale(s, 1.25);
  EXPECT_EQ(sk.uncertainty.bound.m, 1.25 * s.uncertainty.bound.m);
  EXPECT_EQ(sk.uncertainty.bound.d, 1.25 * s.uncertainty.bound.d);
  EXPECT_EQ(sk.uncertainty.p_error_bound, s.uncertainty.p_error_bound);
}

TEST(SynthesisFront, MaximisesTheCertifiedBoxScaleAndResumesToTheSameFront) {
  // mu_available 0.33 binds in the paper's box at the paper's gains (the synthesis tests above).
  StudyConfig s = small_study(std::string(kSmall) +
                              "objective = \"box_scale\"\nbox_scale = [0.5, 1.5]\nbox_scale_points = 3\n"
                              "box_scale_tolerance = 0.25\n");
  s.requirements.mu_available = 0.33;
  synthesis::SynthesisOptions o;
  o.threads = 2;
  o.progress = false;
  std::vector<synthesis::BoxScaleFront> states;
  const auto whole = synthesis::synthesize_front(
      s, s.synthesis, s.margin, o,
      [&](const synthesis::BoxScaleFront& f, const synthesis::SynthesisResult&) { states.push_back(f); });
  const synthesis::BoxScaleFront& f = whole.front;
  ASSERT_GE(f.points.size(), 3u);
  ASSERT_EQ(states.size(), f.points.size());
  // The grid first, then bisection steps inside the bracket.
  EXPECT_EQ(f.points[0].k, 0.5);
  EXPECT_EQ(f.points[1].k, 1.0);
  EXPECT_EQ(f.points[2].k, 1.5);
  for (size_t i = 3; i < f.points.size(); ++i)
    EXPECT_TRUE(f.points[i].bisection) << i;
  // The point at k = 1 is the synthesis of the study itself (objective "change").
  StudyConfig at_one = s;
  at_one.synthesis.objective = "change";
  at_one.synthesis.box_scale_lo = at_one.synthesis.box_scale_hi = 1.0;
  synthesis::SynthesisOptions po = o;
  po.verify = false;
  const auto plain = synthesis::synthesize(at_one, at_one.synthesis, at_one.margin, po);
  EXPECT_EQ(f.points[1].y, plain.y);
  EXPECT_EQ(f.points[1].certified, plain.certified);
  EXPECT_EQ(f.points[1].simulations, plain.simulations);
  // The bracket: k_certified certified, k_failed not, to the tolerance (this case has both: the
  // smallest box certifies, the largest does not).
  ASSERT_TRUE(std::isfinite(f.k_certified) && std::isfinite(f.k_failed))
      << synthesis::front_summary(s.synthesis, f);
  EXPECT_LT(f.k_certified, f.k_failed);
  EXPECT_LE(f.k_failed - f.k_certified, s.synthesis.box_scale_tolerance * f.k_failed);
  ASSERT_GE(f.chosen, 0);
  const synthesis::FrontPoint& chosen = f.points[static_cast<size_t>(f.chosen)];
  if (std::isfinite(f.k_certified)) {
    EXPECT_TRUE(chosen.certified);
    EXPECT_EQ(chosen.k, f.k_certified);
    EXPECT_TRUE(whole.result.certified);
    EXPECT_EQ(whole.result.y, chosen.y);
    EXPECT_TRUE(f.pareto[static_cast<size_t>(f.chosen)]);
    // The certificate is the search's at the chosen scale: a fresh level there passes.
    CampaignStudy sf = synthesis::study_at_box_scale(s, chosen.k);
    sf.controller = whole.result.gains;
    margin::MarginOptions mo;
    mo.threads = 2;
    mo.progress = false;
    EXPECT_TRUE(margin::deterministic_level(sf, s.margin, mo, sf.uncertainty, false, 1.0).pass);
  }
  // The verification is of the study's own box (campaign.samples fresh samples).
  EXPECT_EQ(whole.result.verification.samples, s.campaign.samples);
  EXPECT_EQ(whole.result.simulations, f.simulations + whole.result.verification.simulations);
  // Through the file: the front after its second point, resumed, ends as the uninterrupted run.
  const std::string path = (std::filesystem::temp_directory_path() / "bipedmc_front_resume.h5").string();
  synthesis::SynthesisResult root = plain;
  root.complete = false;
  synthesis::write_synthesis(path, s, s.synthesis, root, true, [&](H5Group& g) {
    synthesis::write_front(g, states[1], root.variables.size());
  });
  const synthesis::BoxScaleFront read = synthesis::read_front(path, s, s.synthesis);
  ASSERT_EQ(read.points.size(), 2u);
  EXPECT_EQ(read.points[1].y, f.points[1].y);
  const auto resumed = synthesis::synthesize_front(s, s.synthesis, s.margin, o, nullptr, &read);
  ASSERT_EQ(resumed.front.points.size(), f.points.size());
  for (size_t i = 0; i < f.points.size(); ++i) {
    EXPECT_EQ(resumed.front.points[i].k, f.points[i].k) << i;
    EXPECT_EQ(resumed.front.points[i].y, f.points[i].y) << i;
    EXPECT_EQ(resumed.front.points[i].certified, f.points[i].certified) << i;
  }
  EXPECT_EQ(resumed.front.chosen, f.chosen);
  expect_same(resumed.result, whole.result);
  // A file without a front is refused for a front's resume, naming the file and /front.
  synthesis::write_synthesis(path, s, s.synthesis, root, true);
  try {
    synthesis::read_front(path, s, s.synthesis);
    FAIL() << "a file without /front was read as a front";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/front"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(SynthesisFront, RefusesAScaleThatMakesASymmetricBoundUnphysical) {
  StudyConfig s = small_study(std::string(kSmall) + "box_scale = [1, 3]\n");
  s.uncertainty.side = BoundSide::kSymmetric; // 3 x 0.4 = 1.2: a mass error below -1
  synthesis::SynthesisOptions o;
  o.progress = false;
  try {
    synthesis::synthesize_front(s, s.synthesis, s.margin, o, nullptr);
    FAIL() << "k = 3 of a symmetric 40 % box was accepted";
  } catch (const StudyError& e) {
    EXPECT_EQ(e.key(), "synthesis.box_scale");
  }
}

} // namespace
} // namespace bipedmc
