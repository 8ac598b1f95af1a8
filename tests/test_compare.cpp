// `bipedmc compare`: the statistics on textbook cases (Kolmogorov-Smirnov against the series
// computed here, Fisher's tea-tasting table, the bootstrap of a known shift, Wilcoxon's
// signed-rank and the sign test against R / scipy, the paired bootstrap's power) and the
// command end to end on small campaigns of studies/paper.toml (N = 48, blocks of 8,
// tolerances 1e-8): another seed is "same" (exit 0), a much weaker controller "regressed"
// (exit 1), another box is refused (exit 2); Lambda = 29 against 30 on the same samples is
// paired and regressed, unpaired it is not seen, and a tolerance makes it equivalent; a shard
// (an incomplete campaign) is refused, or flagged with --allow-incomplete.
#include "report/compare.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

namespace bipedmc {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// n standard normal values (Box-Muller on SplitMix64's uniforms), shifted by mu.
std::vector<double> normal_sample(int n, double mu, std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<double> v;
  while (static_cast<int>(v.size()) < n) {
    const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform(); // u1 in (0, 1]
    const double r = std::sqrt(-2.0 * std::log(u1));
    v.push_back(mu + r * std::cos(2.0 * kPi * u2));
    v.push_back(mu + r * std::sin(2.0 * kPi * u2));
  }
  v.resize(static_cast<size_t>(n));
  return v;
}

TEST(SplitMix64, MatchesTheReferenceSequence) {
  // Reference values of splitmix64.c (Vigna) for seed 1234567.
  SplitMix64 rng(1234567);
  EXPECT_EQ(rng.next(), 6457827717110365317ULL);
  EXPECT_EQ(rng.next(), 3203168211198807973ULL);
  SplitMix64 u(7);
  for (int k = 0; k < 1000; ++k) {
    const double x = u.uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
  }
}

TEST(KolmogorovSmirnov, IdenticalSamplesGiveZero) {
  const std::vector<double> x = normal_sample(50, 0.0, 3);
  const KsResult r = ks_two_sample(x, x);
  EXPECT_EQ(r.d, 0.0);
  EXPECT_EQ(r.p, 1.0);
}

/// Exact P(D >= d) for n = m = 10 by brute force over the C(20, 10) arrangements.
double brute_force_ks_p(double d) {
  long total = 0, hits = 0;
  for (unsigned mask = 0; mask < (1u << 20); ++mask) {
    if (__builtin_popcount(mask) != 10) continue;
    ++total;
    int i = 0, j = 0, worst = 0;
    for (int b = 0; b < 20; ++b) {
      (mask >> b & 1u) ? ++i : ++j;
      worst = std::max(worst, std::abs(i - j));
    }
    hits += worst >= static_cast<int>(std::lround(d * 10));
  }
  EXPECT_EQ(total, 184756);
  return static_cast<double>(hits) / static_cast<double>(total);
}

TEST(KolmogorovSmirnov, KnownSmallExampleIsExact) {
  // x = 1..10, y = 6.5..15.5 step 1: F_x - F_y reaches 6/10 at t = 6 (x has 6, y none).
  std::vector<double> x, y;
  for (int k = 1; k <= 10; ++k)
    x.push_back(k), y.push_back(k + 5.5);
  const KsResult r = ks_two_sample(x, y);
  EXPECT_DOUBLE_EQ(r.d, 0.6);
  EXPECT_NEAR(r.p, brute_force_ks_p(0.6), 1e-12);
  EXPECT_NEAR(r.p, 0.05245, 1e-5); // R: ks.test(1:10, 1:10 + 5.5)$p.value
  EXPECT_NEAR(ks_exact_p(10, 10, 0.3), brute_force_ks_p(0.3), 1e-12);
  EXPECT_DOUBLE_EQ(ks_exact_p(10, 10, 1.0), 2.0 / 184756.0);
  // Ties: both samples stepping at the same value.
  EXPECT_DOUBLE_EQ(ks_two_sample({1, 2, 2, 3}, {2, 2, 3, 3}).d, 0.25);
}

TEST(KolmogorovSmirnov, LargeSamplesUseTheKolmogorovSeries) {
  // n = m = 1500 (n m > 10^6): x = 0..1499, y = x + 74.5: 75 x below y_0, D = 75/1500.
  std::vector<double> x, y;
  for (int k = 0; k < 1500; ++k)
    x.push_back(k), y.push_back(k + 74.5);
  const KsResult r = ks_two_sample(x, y);
  EXPECT_NEAR(r.d, 0.05, 1e-15);
  // Independently: lambda = (sqrt(ne) + 0.12 + 0.11 / sqrt(ne)) D, ne = 750, and the series.
  const double ne = std::sqrt(750.0), lambda = (ne + 0.12 + 0.11 / ne) * r.d;
  double q = 0.0;
  for (int k = 1; k <= 100; ++k)
    q += 2.0 * (k % 2 == 1 ? 1.0 : -1.0) * std::exp(-2.0 * k * k * lambda * lambda);
  EXPECT_NEAR(r.p, q, 1e-12);
  // The limit law agrees with the exact distribution at this size.
  EXPECT_NEAR(r.p, ks_exact_p(1500, 1500, 0.05), 0.1 * r.p);
  // Kolmogorov's distribution: Q(1.3581) = 0.05 (the 5 % point).
  EXPECT_NEAR(kolmogorov_q(1.3581), 0.05, 1e-4);
  EXPECT_EQ(kolmogorov_q(0.1), 1.0);
}

TEST(KolmogorovSmirnov, SeesAShiftedNormal) {
  const KsResult r = ks_two_sample(normal_sample(400, 0.0, 11), normal_sample(400, 1.0, 12));
  EXPECT_GT(r.d, 0.3);
  EXPECT_LT(r.p, 1e-6);
  // Same distribution, other seeds: no rejection.
  const KsResult s = ks_two_sample(normal_sample(400, 0.0, 21), normal_sample(400, 0.0, 22));
  EXPECT_GT(s.p, 0.01);
}

TEST(FisherExact, TeaTasting) {
  // Fisher's lady tasting tea: 3 of 4 against 1 of 4, two-sided p = 34/70.
  EXPECT_NEAR(fisher_exact(3, 4, 1, 4), 34.0 / 70.0, 1e-12);
  EXPECT_NEAR(fisher_exact(4, 4, 0, 4), 2.0 / 70.0, 1e-12);
  EXPECT_NEAR(fisher_exact(1, 4, 3, 4), 34.0 / 70.0, 1e-12);
  EXPECT_NEAR(fisher_exact(2, 4, 2, 4), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(fisher_exact(0, 10, 0, 20), 1.0);
  // R: fisher.test(matrix(c(1, 9, 11, 3), 2))$p.value = 0.002759456
  EXPECT_NEAR(fisher_exact(1, 12, 9, 12), 0.002759456, 1e-8);
  EXPECT_THROW(fisher_exact(5, 4, 0, 4), std::invalid_argument);
}

TEST(BootstrapQuantileShift, FindsAKnownShiftAndIsDeterministic) {
  const std::vector<double> x = normal_sample(500, 0.0, 5), y = normal_sample(500, 0.5, 6);
  const auto s = bootstrap_quantile_shift(x, y, {0.5, 0.9}, 0.95, 1000, 1);
  ASSERT_EQ(s.size(), 2u);
  for (const QuantileShift& q : s) {
    EXPECT_LT(q.lo, 0.5) << q.p;
    EXPECT_GT(q.hi, 0.5) << q.p;
    EXPECT_GT(q.lo, 0.0) << q.p;
    EXPECT_LE(q.lo, q.shift);
    EXPECT_GE(q.hi, q.shift);
  }
  const auto again = bootstrap_quantile_shift(x, y, {0.5, 0.9}, 0.95, 1000, 1);
  EXPECT_EQ(again[1].lo, s[1].lo);
  EXPECT_EQ(again[1].hi, s[1].hi);
  const auto same = bootstrap_quantile_shift(x, x, {0.5}, 0.95, 1000, 2);
  EXPECT_EQ(same[0].shift, 0.0);
  EXPECT_LT(same[0].lo, 0.0);
  EXPECT_GT(same[0].hi, 0.0);
}

TEST(SignTest, BinomialTails) {
  // 9 worse, 1 better, 2 equal: 2 P(K <= 1), K ~ B(10, 1/2) = 2 * 11 / 1024 (scipy binomtest).
  const SignTestResult r = sign_test({1, 2, 3, 4, 5, 6, 7, 8, 9, -1, 0, 0});
  EXPECT_EQ(r.positive, 9);
  EXPECT_EQ(r.negative, 1);
  EXPECT_EQ(r.zero, 2);
  EXPECT_NEAR(r.p, 22.0 / 1024.0, 1e-15);
  std::vector<double> d(100, -1.0);
  std::fill(d.begin(), d.begin() + 30, 1.0);
  EXPECT_NEAR(sign_test(d).p, 7.85013964559367e-05, 1e-12); // scipy.stats.binomtest(30, 100)
  EXPECT_EQ(sign_test({0, 0, std::nan("")}).p, 1.0);
  EXPECT_EQ(sign_test({1, -1}).p, 1.0); // capped at 1
}

TEST(WilcoxonSignedRank, ExactOnRsDepressionData) {
  // R's ?wilcox.test (Hollander & Wolfe): x - y of the depression scale, V = 40, two-sided
  // p = 0.0390625 (= 2 * 10 / 512).
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30},
                            y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  std::vector<double> d;
  for (size_t i = 0; i < x.size(); ++i)
    d.push_back(x[i] - y[i]);
  const WilcoxonResult r = wilcoxon_signed_rank(d);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.n, 9);
  EXPECT_DOUBLE_EQ(r.w_plus, 40.0);
  EXPECT_NEAR(r.p, 0.0390625, 1e-14);
  for (double& v : d)
    v = -v; // symmetric: the same p the other way round
  EXPECT_NEAR(wilcoxon_signed_rank(d).p, 0.0390625, 1e-14);
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank(d).w_plus, 5.0);
  // Every sign pattern of n = 3 (ranks 1, 2, 3): P(W+ >= 6) = 1/8, two-sided 1/4.
  EXPECT_NEAR(wilcoxon_signed_rank({1, 2, 3}).p, 0.25, 1e-15);
  EXPECT_EQ(wilcoxon_signed_rank({0, 0}).p, 1.0);
}

TEST(WilcoxonSignedRank, NormalApproximationWithTiesMatchesScipy) {
  // 57 differences, one zero (dropped), ties among |d|: scipy.stats.wilcoxon(d,
  // zero_method="wilcox", correction=True, method="approx") gives p = 9.954437308874603e-10,
  // and W+ = 1547.5 from scipy.stats.rankdata.
  const std::vector<double> d = {1,  2,  2,  3,  -1, 4,  4,  4,  5,  -2, 6,  7,  0,  8,  -3, 9,  10, 10, 11,
                                 12, -4, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, -5, 23, 24, 25, 26, 27, 28,
                                 29, 30, 31, 32, 33, 34, 35, 36, -6, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46};
  ASSERT_EQ(d.size(), 57u);
  const WilcoxonResult r = wilcoxon_signed_rank(d);
  EXPECT_FALSE(r.exact);
  EXPECT_EQ(r.n, 56);
  EXPECT_DOUBLE_EQ(r.w_plus, 1547.5);
  EXPECT_NEAR(r.p, 9.954437308874603e-10, 1e-6 * 9.954437308874603e-10);
}

TEST(PairedBootstrap, SeesASmallShiftTheUnpairedOneCannot) {
  // y = x + 0.01 per sample, spread 1: the pairs make the shift exact, the unpaired resampling
  // drowns it in the spread of the median (se ~ 0.056 at n = 500).
  const std::vector<double> x = normal_sample(500, 0.0, 31);
  std::vector<double> y = x;
  for (double& v : y)
    v += 0.01;
  const auto paired = paired_bootstrap_quantile_shift(x, y, {0.5, 0.9}, 0.95, 500, 1);
  const auto unpaired = bootstrap_quantile_shift(x, y, {0.5, 0.9}, 0.95, 500, 1);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(paired[k].shift, 0.01, 1e-12);
    EXPECT_NEAR(paired[k].lo, 0.01, 1e-12);
    EXPECT_NEAR(paired[k].hi, 0.01, 1e-12);
    EXPECT_LT(paired[k].se, 1e-12);
    EXPECT_LT(unpaired[k].lo, 0.0);
    EXPECT_GT(unpaired[k].hi, 0.02);
    EXPECT_GT(unpaired[k].se, 0.02);
  }
  // Deterministic, and refusing samples of unequal length.
  EXPECT_EQ(paired_bootstrap_quantile_shift(x, normal_sample(500, 0.0, 32), {0.5}, 0.95, 200, 4)[0].lo,
            paired_bootstrap_quantile_shift(x, normal_sample(500, 0.0, 32), {0.5}, 0.95, 200, 4)[0].lo);
  EXPECT_THROW(paired_bootstrap_quantile_shift(x, {1.0}, {0.5}, 0.95, 10, 1), std::invalid_argument);
}

TEST(Tolerance, ParsesRelativeAbsoluteAndRates) {
  auto [name, t] = parse_tolerance("mu_required=2%");
  EXPECT_EQ(name, "mu_required");
  EXPECT_TRUE(t.relative);
  EXPECT_DOUBLE_EQ(t.value, 0.02);
  std::tie(name, t) = parse_tolerance("max_abs_e_x_h=0.001");
  EXPECT_FALSE(t.relative);
  EXPECT_DOUBLE_EQ(t.value, 0.001);
  std::tie(name, t) = parse_tolerance("failure_rate=1%"); // percentage points of the rate
  EXPECT_FALSE(t.relative);
  EXPECT_DOUBLE_EQ(t.value, 0.01);
  EXPECT_EQ(parse_tolerance("all=5%").first, "all");
  EXPECT_EQ(parse_tolerance("alpha_margin=0").second.value, 0.0);
  for (const char* bad : {"mu=2%", "mu_required", "mu_required=", "=2", "mu_required=-1", "mu_required=2x",
                          "mu_required=nan", "mu_required=%"})
    EXPECT_THROW(parse_tolerance(bad), UsageError) << bad;
}

// ---------------------------------------------------------------------------------------
// End to end

std::string fast_paper_text() {
  return with_key(with_key(paper_text(), "integrator", "abs_tol", "1e-8"), "integrator", "rel_tol", "1e-8");
}

class CompareCli : public CampaignTest {
protected:
  std::string campaign(const std::string& name, const std::string& text, const Args& extra = {}) {
    const std::string out = path(name + ".h5");
    Args args{"campaign",  study_file("compare_" + name, text),
              "--samples", "48",
              "--threads", "2",
              "--quiet",   "--no-search",
              "--out",     out};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome o = run(args);
    EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 1) << o.all();
    return out;
  }
};

TEST_F(CompareCli, AnotherSeedIsTheSame) {
  const std::string a = campaign("base", fast_paper_text()),
                    b = campaign("seed3", fast_paper_text(), {"--seed", "3"});
  const std::string json_path = path("cmp.json");
  const Outcome o = run({"compare", a, b, "--json", json_path});
  EXPECT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.out.find("**Verdict: same**"), std::string::npos) << o.all();
  EXPECT_NE(o.out.find("false-alarm rate <= 0.01"), std::string::npos) << o.all();
  const auto j = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(j["verdict"], "same");
  EXPECT_EQ(j["baseline"]["seed"], "20261213");
  EXPECT_EQ(j["candidate"]["seed"], "3");
  EXPECT_EQ(j["paired"], false);
  EXPECT_EQ(j["metrics"].size(), 9u); // every headline of the report, nu and the alpha margin included
  EXPECT_TRUE(j["metrics"].contains("nu_realized"));
  EXPECT_TRUE(j["metrics"]["alpha_margin"].contains("ks"));
  EXPECT_EQ(j["tests"], 11);
  EXPECT_NE(o.out.find("max_abs_e_x_h [µm]"), std::string::npos)
      << o.out; // the report's units beside the shifts
  // A campaign against itself: paired, every difference 0, p = 1, every shift 0.
  const Outcome self = run({"compare", a, a, "--json", json_path, "--bootstrap", "200"});
  EXPECT_EQ(self.exit_code, 0) << self.all();
  const auto s = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(s["paired"], true);
  for (const auto& [name, m] : s["metrics"].items()) {
    EXPECT_EQ(m["test"]["p"], 1.0) << name;
    EXPECT_EQ(m["sign_test"]["equal"], m["pairs"]) << name;
    EXPECT_EQ(m["quantile_shifts"][0]["shift"], 0.0) << name;
  }
  // Unpaired on request: D = 0 everywhere.
  EXPECT_EQ(run({"compare", a, a, "--json", json_path, "--bootstrap", "200", "--unpaired"}).exit_code, 0);
  const auto u = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(u["paired"], false);
  for (const auto& [name, m] : u["metrics"].items()) {
    EXPECT_EQ(m["ks"]["d"], 0.0) << name;
    EXPECT_EQ(m["ks"]["p"], 1.0) << name;
  }
}

TEST_F(CompareCli, AWeakerControllerRegresses) {
  const std::string a = campaign("base", fast_paper_text());
  std::string weak = with_key(fast_paper_text(), "controller", "sigma", "[0.5, 0.5, 0.5]");
  weak = with_key(weak, "controller", "eta", "[5, 5, 5, 5, 5]");
  // The default alpha: with (21) these gains would be infeasible, a failure-rate regression.
  weak = with_key(weak, "controller", "alpha_from_epsilon", "false");
  const std::string b = campaign("weak", weak, {"--seed", "5"});
  const std::string json_path = path("cmp.json");
  const Outcome o = run({"compare", a, b, "--json", json_path});
  EXPECT_EQ(o.exit_code, 1) << o.all();
  EXPECT_NE(o.out.find("**Verdict: regressed**"), std::string::npos) << o.all();
  const auto j = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(j["verdict"], "regressed");
  for (const char* name : {"max_abs_e_x_h", "max_abs_e_y_h", "max_abs_e_theta_3"}) {
    EXPECT_EQ(j["metrics"][name]["verdict"], "regressed") << name;
    EXPECT_GT(j["metrics"][name]["quantile_shifts"][0]["ci"][0].get<double>(), 0.0) << name;
  }
  EXPECT_EQ(j["rates"]["failure_rate"]["verdict"], "same");
  // The other way round, the weak controller is the baseline: the paper's gains improve on it.
  const Outcome back = run({"compare", b, a});
  EXPECT_EQ(back.exit_code, 0) << back.all();
  EXPECT_NE(back.out.find("**Verdict: improved**"), std::string::npos) << back.all();
}

TEST_F(CompareCli, LambdaOneLessOnTheSameSamplesIsPairedAndRegressed) {
  const std::string a = campaign("base", fast_paper_text());
  const std::string b =
      campaign("lambda29", with_key(fast_paper_text(), "controller", "Lambda", "[29, 29, 29]"));
  const std::string json_path = path("cmp.json");
  const Outcome o = run({"compare", a, b, "--json", json_path, "--bootstrap", "500"});
  EXPECT_EQ(o.exit_code, 1) << o.all();
  EXPECT_NE(o.out.find("**Paired**"), std::string::npos) << o.out;
  const auto j = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(j["paired"], true);
  EXPECT_EQ(j["verdict"], "regressed");
  // Every pair of the hip's horizontal tracking error is worse: W+ = 48 * 49 / 2, exact
  // p = 2 / 2^48, the sign test 2 / 2^48 too, and every paired bootstrap shift > 0.
  const auto& ex = j["metrics"]["max_abs_e_x_h"];
  EXPECT_EQ(ex["verdict"], "regressed");
  EXPECT_EQ(ex["pairs"], 48);
  EXPECT_EQ(ex["sign_test"]["worse"], 48);
  EXPECT_TRUE(ex["test"]["exact"].get<bool>());
  EXPECT_NEAR(ex["test"]["p"].get<double>(), std::ldexp(2.0, -48), 1e-25);
  EXPECT_GT(ex["quantile_shifts"][0]["ci"][0].get<double>(), 0.0);
  const double rel = ex["paired_differences"]["median_relative"].get<double>();
  EXPECT_GT(rel, 0.005);
  EXPECT_LT(rel, 0.1);
  // The same files unpaired (as compare did before): the KS test cannot see it at N = 48.
  const Outcome u = run({"compare", a, b, "--json", json_path, "--bootstrap", "500", "--unpaired"});
  EXPECT_EQ(u.exit_code, 0) << u.all();
  EXPECT_EQ(nlohmann::json::parse(slurp(json_path))["verdict"], "same");
  // A margin of 20 % on every metric: the shift (a few %) is too small to matter, and shown so.
  const Outcome t =
      run({"compare", a, b, "--json", json_path, "--bootstrap", "500", "--tolerance", "all=20%"});
  EXPECT_EQ(t.exit_code, 0) << t.all();
  const auto jt = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(jt["verdict"], "same");
  EXPECT_EQ(jt["metrics"]["max_abs_e_x_h"]["tolerance"]["equivalent"], true);
  EXPECT_NE(t.out.find("equivalent"), std::string::npos) << t.out;
  // A margin far below the shift: regressed again.
  const double q50 = ex["quantile_shifts"][0]["shift"].get<double>();
  const Outcome r = run({"compare", a, b, "--json", json_path, "--bootstrap", "500", "--tolerance",
                         "max_abs_e_x_h=" + std::to_string(q50 / 10.0)});
  EXPECT_EQ(r.exit_code, 1) << r.all();
  EXPECT_EQ(nlohmann::json::parse(slurp(json_path))["metrics"]["max_abs_e_x_h"]["verdict"], "regressed");
  EXPECT_EQ(run({"compare", a, b, "--tolerance", "mu=2%"}).exit_code, 2);

  // The same margin stated in the candidate's study ([compare] tolerance): the same verdict
  // without an option, named in the output; the command line replaces the study's NAME.
  const std::string s = campaign("lambda29_margin",
                                 with_key(with_key(fast_paper_text(), "controller", "Lambda", "[29, 29, 29]"),
                                          "compare", "tolerance", "\"all=20%\""));
  const Outcome st = run({"compare", a, s, "--json", json_path, "--bootstrap", "500"});
  EXPECT_EQ(st.exit_code, 0) << st.all();
  const auto js = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(js["verdict"], "same");
  EXPECT_EQ(js["metrics"]["max_abs_e_x_h"]["tolerance"], jt["metrics"]["max_abs_e_x_h"]["tolerance"]);
  EXPECT_EQ(js["tolerances_from_study"]["all"], "all=20%");
  EXPECT_NE(st.out.find("Margins from the candidate study's `[compare] tolerance`: all=20%"),
            std::string::npos)
      << st.out;
  const Outcome over = run({"compare", a, s, "--json", json_path, "--bootstrap", "500", "--tolerance",
                            "max_abs_e_x_h=" + std::to_string(q50 / 10.0)});
  EXPECT_EQ(over.exit_code, 1) << over.all();
  const auto jo = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(jo["metrics"]["max_abs_e_x_h"]["verdict"], "regressed");
  EXPECT_EQ(jo["tolerances_from_study"]["all"], "all=20%"); // the study's "all" still covers the others
  // A malformed list is refused when the study is read, naming the key.
  const Outcome bad = run({"campaign",
                           study_file("compare_bad", with_key(fast_paper_text(), "compare", "tolerance",
                                                              "\"mu_required=2%, peak_tau\"")),
                           "--samples", "4", "--quiet", "--out", path("bad.h5")});
  EXPECT_EQ(bad.exit_code, 2) << bad.all();
  EXPECT_NE(bad.err.find("compare.tolerance"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("'peak_tau': expected NAME=VALUE"), std::string::npos) << bad.err;
}

TEST_F(CompareCli, AnIncompleteCampaignIsRefusedOrFlagged) {
  const std::string a = campaign("base", fast_paper_text());
  const std::string half = campaign("half", fast_paper_text(), {"--shard", "0/2"});
  const Outcome o = run({"compare", a, half});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("24 of 48 samples done"), std::string::npos) << o.all();
  EXPECT_TRUE(o.out.empty()) << o.all();
  const std::string json_path = path("cmp.json");
  const Outcome f =
      run({"compare", a, half, "--allow-incomplete", "--json", json_path, "--bootstrap", "200"});
  EXPECT_EQ(f.exit_code, 0) << f.all();
  EXPECT_NE(f.out.find("Warning: incomplete campaign"), std::string::npos) << f.out;
  const auto j = nlohmann::json::parse(slurp(json_path));
  EXPECT_EQ(j["paired"], true); // the done samples are the same samples
  EXPECT_EQ(j["incomplete"].size(), 1u);
  EXPECT_EQ(j["metrics"]["mu_required"]["pairs"], 24);
  EXPECT_EQ(j["metrics"]["mu_required"]["test"]["p"], 1.0); // the shard computed them identically
}

TEST_F(CompareCli, RefusesAnotherBoxAndBadInput) {
  const std::string a = campaign("base", fast_paper_text());
  const std::string b = campaign("m03", with_key(fast_paper_text(), "uncertainty", "m", "0.3"));
  const Outcome o = run({"compare", a, b});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("uncertainty bound m differs"), std::string::npos) << o.all();
  EXPECT_TRUE(o.out.empty()) << o.all();
  const std::string c = campaign("sym", with_key(fast_paper_text(), "uncertainty", "side", "\"symmetric\""));
  const Outcome side = run({"compare", a, c});
  EXPECT_EQ(side.exit_code, 2) << side.all();
  EXPECT_NE(side.err.find("uncertainty side differs"), std::string::npos) << side.all();
  EXPECT_EQ(run({"compare", a, path("missing.h5")}).exit_code, 2);
  EXPECT_EQ(run({"compare", a, a, "--alpha", "2"}).exit_code, 2);
}

} // namespace
} // namespace bipedmc
