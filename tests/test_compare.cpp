// `bipedmc compare`: the statistics on textbook cases (Kolmogorov-Smirnov against the series
// computed here, Fisher's tea-tasting table, the bootstrap of a known shift) and the command
// end to end on small campaigns of studies/paper.toml (N = 48, blocks of 8, tolerances 1e-8):
// another seed is "same" (exit 0), a much weaker controller "regressed" (exit 1), another box
// is refused (exit 2).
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
              "--quiet",   "--out",
              out};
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
  EXPECT_EQ(j["metrics"].size(), 7u);
  EXPECT_EQ(j["tests"], 9);
  // A campaign against itself: D = 0 everywhere, every shift 0.
  const Outcome self = run({"compare", a, a, "--json", json_path, "--bootstrap", "200"});
  EXPECT_EQ(self.exit_code, 0) << self.all();
  const auto s = nlohmann::json::parse(slurp(json_path));
  for (const auto& [name, m] : s["metrics"].items()) {
    EXPECT_EQ(m["ks"]["d"], 0.0) << name;
    EXPECT_EQ(m["ks"]["p"], 1.0) << name;
    EXPECT_EQ(m["quantile_shifts"][0]["shift"], 0.0) << name;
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
