// Distributions inside the box through the campaign's sampler (src/uq/README.md,
// "Distributions"): the default (uniform, independent) gives the values of the previous formula
// E (2u - 1) / E u bit for bit, for every design and in map_normal (`bipedmc rare`); sampled
// marginals match Marginal::cdf (Kolmogorov-Smirnov) with their closed-form mean and sd; the
// normal scores of m_k and I_k have the configured correlation; a Latin hypercube keeps one point
// per equal-probability stratum through the marginals; a non-uniform, correlated campaign is the
// same file on 1 and 2 threads; bad input is refused with the file and the key.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>

#include "campaign_test_util.hpp"
#include "config/study_config.hpp"
#include "config/study_equality.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"
#include "uq/marginals.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {
namespace {

constexpr SamplingDesign kDesigns[] = {SamplingDesign::kRandom, SamplingDesign::kLatinHypercube,
                                       SamplingDesign::kSobol, SamplingDesign::kCorners};

UncertaintyConfig paper_box(BoundSide side) {
  UncertaintyConfig u;
  u.side = side;
  u.bound.l = Vec5(0.1, 0.05, 0.0, 0.1, 0.02); // an inactive coordinate among them
  u.p_error_bound = Vec3(0.001, 0.0, 0.002);
  return u;
}

// ---------------------------------------------------------------------------------------
// The default is the box of before, bit for bit

TEST(DistributionDefaults, SamplesAreThePreviousFormulaBitForBit) {
  for (const BoundSide side : {BoundSide::kSymmetric, BoundSide::kOneSided})
    for (const SamplingDesign design : kDesigns) {
      SCOPED_TRACE(std::string(to_string(design)) + " " + to_string(side));
      const UncertaintyConfig u = paper_box(side);
      ASSERT_TRUE(u.uniform_independent());
      const Sampler s(design, u, 64, 7);
      EXPECT_TRUE(s.uniform_independent());
      std::vector<double> unit(static_cast<size_t>(s.active_dimensions()));
      for (long i = 0; i < 64; ++i) {
        s.unit_point(i, unit.data());
        const auto v = s.sample(i);
        std::array<double, kNumSampled> expected{};
        for (size_t j = 0; j < unit.size(); ++j) {
          const auto c = static_cast<size_t>(s.active_coordinates()[j]);
          const bool one = side == BoundSide::kOneSided && c < kNumSampledParams;
          expected[c] = one ? s.bounds()[c] * unit[j] : s.bounds()[c] * (2.0 * unit[j] - 1.0);
        }
        for (size_t c = 0; c < kNumSampled; ++c)
          ASSERT_EQ(std::signbit(v[c]) ? -1 : 1, std::signbit(expected[c]) ? -1 : 1) << "sample " << i;
        ASSERT_EQ(0, std::memcmp(v.data(), expected.data(), sizeof v)) << "sample " << i;
      }
    }
}

TEST(DistributionDefaults, MapNormalIsPhiThenThePreviousFormula) {
  const UncertaintyConfig u = paper_box(BoundSide::kOneSided);
  const Sampler s(SamplingDesign::kRandom, u, 1, 1);
  const boost::math::normal_distribution<double> normal;
  const int d = s.active_dimensions();
  std::vector<double> z(static_cast<size_t>(d));
  for (int trial = 0; trial < 50; ++trial) {
    for (int j = 0; j < d; ++j)
      z[static_cast<size_t>(j)] = std::sin(1.7 * trial + 0.37 * j) * 4.0;
    const auto v = s.map_normal(z.data());
    for (int j = 0; j < d; ++j) {
      const auto c = static_cast<size_t>(s.active_coordinates()[static_cast<size_t>(j)]);
      const double uu = boost::math::cdf(normal, z[static_cast<size_t>(j)]);
      const double expected = c < kNumSampledParams ? s.bounds()[c] * uu : s.bounds()[c] * (2.0 * uu - 1.0);
      ASSERT_EQ(v[c], expected);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Marginal statistics and correlation of a sampled design

/// Kolmogorov-Smirnov distance of the sample x to the cdf F.
template <class F> double ks_distance(std::vector<double> x, const F& cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (size_t k = 0; k < x.size(); ++k) {
    const double f = cdf(x[k]);
    d = std::max({d, f - static_cast<double>(k) / n, static_cast<double>(k + 1) / n - f});
  }
  return d;
}

/// Variance of a marginal in closed form: truncated normal (Johnson, Kotz & Balakrishnan,
/// eq. 13.135) and triangular ((a^2 + b^2 + c^2 - ab - ac - bc) / 18).
double variance(const uq::Marginal& m) {
  if (m.kind == uq::MarginalKind::kTriangular)
    return (m.lo * m.lo + m.hi * m.hi + m.mode * m.mode - m.lo * m.hi - m.lo * m.mode - m.hi * m.mode) / 18.0;
  if (m.kind == uq::MarginalKind::kUniform) return (m.hi - m.lo) * (m.hi - m.lo) / 12.0;
  const boost::math::normal_distribution<double> n;
  const double a = (m.lo - m.mean) / m.sd, b = (m.hi - m.mean) / m.sd;
  const double z = boost::math::cdf(n, b) - boost::math::cdf(n, a);
  const double pa = boost::math::pdf(n, a), pb = boost::math::pdf(n, b);
  return m.sd * m.sd * (1.0 + (a * pa - b * pb) / z - ((pa - pb) / z) * ((pa - pb) / z));
}

double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    mx += x[k] / n;
    my += y[k] / n;
  }
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
    syy += (y[k] - my) * (y[k] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

UncertaintyConfig distributed_box(BoundSide side) {
  UncertaintyConfig u;
  u.side = side;
  u.dist_m.kind = uq::MarginalKind::kTruncatedNormal;
  u.dist_m.sd = Vec5(0.5, 0.5, 1.0 / 3.0, 0.5, 2.0);
  u.dist_I.kind = uq::MarginalKind::kTruncatedNormal;
  u.dist_I.sd = Vec5::Constant(0.5);
  u.dist_l.kind = uq::MarginalKind::kTriangular;
  u.dist_l.mode =
      side == BoundSide::kOneSided ? Vec5(0.0, 0.2, 0.5, 1.0, 0.3) : Vec5(-1.0, -0.3, 0.0, 0.6, 1.0);
  u.correlation_m_I = Vec5(0.8, 0.0, -0.5, 0.3, 0.0);
  return u;
}

class DistributionStatistics : public ::testing::TestWithParam<std::tuple<SamplingDesign, BoundSide>> {};

TEST_P(DistributionStatistics, MarginalsAndNormalScoreCorrelationMatchTheStudy) {
  const auto [design, side] = GetParam();
  const UncertaintyConfig u = distributed_box(side);
  const long n = 4000;
  const Sampler s(design, u, n, 11);
  EXPECT_TRUE(s.correlated());
  EXPECT_FALSE(s.uniform_independent());
  std::vector<std::vector<double>> x(kNumSampledParams, std::vector<double>(static_cast<size_t>(n)));
  for (long i = 0; i < n; ++i) {
    const auto v = s.sample(i);
    for (int c = 0; c < kNumSampledParams; ++c)
      x[static_cast<size_t>(c)][static_cast<size_t>(i)] = v[static_cast<size_t>(c)];
  }
  // KS: 1.95 / sqrt(N) is the 0.1 % critical value of the asymptotic Kolmogorov distribution
  // (for independent draws; LHS and Sobol' are closer to the cdf than that).  Mean and sd
  // within 4 standard errors (the sd's for a near-normal sample: sd / sqrt(2N)).
  const boost::math::normal_distribution<double> normal;
  std::vector<std::vector<double>> scores(kNumSampledParams);
  for (int c = 0; c < kNumSampledParams; ++c) {
    SCOPED_TRACE(kSampledNames[static_cast<size_t>(c)]);
    const uq::Marginal m = parameter_marginal(u, c);
    const std::vector<double>& xc = x[static_cast<size_t>(c)];
    for (double v : xc)
      ASSERT_TRUE(v >= m.lo && v <= m.hi) << v;
    EXPECT_LT(ks_distance(xc, [&](double v) { return m.cdf(v); }), 1.95 / std::sqrt(static_cast<double>(n)));
    double mean = 0, var = 0;
    for (double v : xc)
      mean += v / static_cast<double>(n);
    for (double v : xc)
      var += (v - mean) * (v - mean) / static_cast<double>(n - 1);
    const double sd = std::sqrt(variance(m));
    EXPECT_NEAR(mean, m.expectation(), 4.0 * sd / std::sqrt(static_cast<double>(n)));
    EXPECT_NEAR(std::sqrt(var), sd, 4.0 * sd / std::sqrt(2.0 * static_cast<double>(n)) + 1e-3 * sd);
    for (double v : xc)
      scores[static_cast<size_t>(c)].push_back(
          boost::math::quantile(normal, std::clamp(m.cdf(v), 1e-12, 1.0 - 1e-12)));
  }
  // Normal scores of (m_k, I_k): r within 4 standard errors (1 - rho^2) / sqrt(N) of rho;
  // the other pairs uncorrelated.
  for (int k = 0; k < 5; ++k) {
    const double rho = u.correlation_m_I[k];
    const double r = correlation(scores[static_cast<size_t>(k)], scores[static_cast<size_t>(5 + k)]);
    EXPECT_NEAR(r, rho, 4.0 * (1.0 - rho * rho) / std::sqrt(static_cast<double>(n)) + 0.005)
        << "link " << k + 1;
    EXPECT_NEAR(correlation(scores[static_cast<size_t>(k)], scores[static_cast<size_t>(10 + k)]), 0.0,
                4.0 / std::sqrt(static_cast<double>(n)));
  }
}

INSTANTIATE_TEST_SUITE_P(Designs, DistributionStatistics,
                         ::testing::Combine(::testing::Values(SamplingDesign::kRandom,
                                                              SamplingDesign::kLatinHypercube,
                                                              SamplingDesign::kSobol),
                                            ::testing::Values(BoundSide::kSymmetric, BoundSide::kOneSided)),
                         [](const auto& info) {
                           return std::string(to_string(std::get<0>(info.param))) + "_" +
                                  to_string(std::get<1>(info.param));
                         });

TEST(DistributionSampling, LatinHypercubeKeepsOnePointPerEqualProbabilityStratum) {
  // Without a correlation the marginals map each coordinate monotonically: the j-th smallest
  // value lies in [Q(j/N), Q((j+1)/N)], one per stratum of probability 1/N.
  for (const BoundSide side : {BoundSide::kSymmetric, BoundSide::kOneSided}) {
    UncertaintyConfig u = distributed_box(side);
    u.correlation_m_I.setZero();
    const long n = 97;
    const Sampler s(SamplingDesign::kLatinHypercube, u, n, 5);
    for (int c = 0; c < kNumSampledParams; ++c) {
      const uq::Marginal m = parameter_marginal(u, c);
      std::vector<double> xc;
      for (long i = 0; i < n; ++i)
        xc.push_back(s.sample(i)[static_cast<size_t>(c)]);
      std::sort(xc.begin(), xc.end());
      for (long j = 0; j < n; ++j) {
        const double nd = static_cast<double>(n);
        ASSERT_GE(xc[static_cast<size_t>(j)], m.quantile(static_cast<double>(j) / nd)) << c << " " << j;
        ASSERT_LE(xc[static_cast<size_t>(j)], m.quantile(static_cast<double>(j + 1) / nd)) << c << " " << j;
      }
    }
  }
}

TEST(DistributionSampling, CornersAreTheBoxVerticesWhateverTheDistribution) {
  const UncertaintyConfig u = distributed_box(BoundSide::kSymmetric);
  const Sampler s(SamplingDesign::kCorners, u, 32, 3);
  const Sampler box(SamplingDesign::kCorners, UncertaintyConfig{}, 32, 3);
  for (long i = 0; i < 32; ++i) {
    const auto a = s.sample(i), b = box.sample(i);
    for (size_t c = 0; c < kNumSampled; ++c)
      ASSERT_EQ(a[c], b[c]) << i << " " << c;
  }
}

TEST(DistributionSampling, AnInactivePartnerLeavesACoordinateStandardNormal) {
  // correlation_m_I on a link whose inertia bound is 0: the mass keeps its marginal.
  UncertaintyConfig u;
  u.dist_m.kind = uq::MarginalKind::kTruncatedNormal;
  u.dist_m.sd.setConstant(10.0); // nearly uniform: a shrunk normal score would show
  u.bound.I[0] = 0.0;
  u.correlation_m_I[0] = 0.9;
  const long n = 2000;
  const Sampler s(SamplingDesign::kLatinHypercube, u, n, 2);
  EXPECT_FALSE(s.correlated());
  std::vector<double> x;
  for (long i = 0; i < n; ++i)
    x.push_back(s.sample(i)[0]);
  const uq::Marginal m = parameter_marginal(u, 0);
  EXPECT_LT(ks_distance(x, [&](double v) { return m.cdf(v); }), 1.95 / std::sqrt(static_cast<double>(n)));
}

// ---------------------------------------------------------------------------------------
// Study keys: read, refused, written back

TEST(DistributionKeys, ReadWriteRoundTripAndSummary) {
  const std::string text = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
  std::string t = with_key(text, "uncertainty", "distribution_m", "\"truncated_normal\"");
  t = with_key(t, "uncertainty", "sd_m", "0.5");
  t = with_key(t, "uncertainty", "distribution_l", "\"triangular\"");
  t = with_key(t, "uncertainty", "mode_l", "[0, 0.1, 0.2, 0.3, 0.5]");
  t = with_key(t, "uncertainty", "correlation_m_I", "0.8");
  const StudyConfig s = parse_study(t, "dist.toml");
  EXPECT_EQ(s.uncertainty.dist_m.kind, uq::MarginalKind::kTruncatedNormal);
  EXPECT_EQ(s.uncertainty.dist_l.mode[4], 0.5);
  EXPECT_EQ(s.uncertainty.correlation_m_I[3], 0.8);
  EXPECT_EQ(distribution_summary(s.uncertainty),
            "m truncated_normal (sd 0.5 E), l triangular (mode [0, 0.1, 0.2, 0.3, 0.5] E), others uniform; "
            "m-I correlation 0.8");
  EXPECT_EQ(distribution_summary(UncertaintyConfig{}), "uniform, independent");
  const StudyConfig back = parse_study(format_study_toml(s), "back.toml");
  EXPECT_TRUE(setting_differences(s, back).empty());
}

struct BadKey {
  const char* name;
  std::vector<std::pair<std::string, std::string>> keys;
  const char* key; ///< the dotted key the message must name
  const char* message;
};

class DistributionBadKey : public ::testing::TestWithParam<BadKey> {};

TEST_P(DistributionBadKey, IsRefusedNamingFileAndKey) {
  const BadKey& b = GetParam();
  std::string t = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
  for (const auto& [k, v] : b.keys)
    t = with_key(t, "uncertainty", k, v);
  try {
    (void)parse_study(t, "bad.toml");
    ADD_FAILURE() << "accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.toml"), std::string::npos) << what;
    EXPECT_NE(what.find(std::string("'") + b.key + "'"), std::string::npos) << what;
    EXPECT_NE(what.find(b.message), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Keys, DistributionBadKey,
    ::testing::Values(BadKey{"sd_zero",
                             {{"distribution_m", "\"truncated_normal\""}, {"sd_m", "0"}},
                             "uncertainty.sd_m",
                             "must be in (0, 10], got 0"},
                      BadKey{"sd_negative",
                             {{"sd_I", "[0.5, 0.5, -0.1, 0.5, 0.5]"}},
                             "uncertainty.sd_I",
                             "element 3 of 5: must be in (0, 10]"},
                      BadKey{"mode_outside",
                             {{"distribution_l", "\"triangular\""}, {"mode_l", "1.5"}},
                             "uncertainty.mode_l",
                             "in [-1, 1]"},
                      BadKey{"mode_below_one_sided",
                             {{"side", "\"one_sided\""},
                              {"distribution_d", "\"triangular\""},
                              {"mode_d", "[0, 0, -0.2, 0, 0]"}},
                             "uncertainty.mode_d",
                             "element 3 of 5: must be in [0, 1] with side = \"one_sided\""},
                      BadKey{
                          "rho_one", {{"correlation_m_I", "1"}}, "uncertainty.correlation_m_I", "in (-1, 1)"},
                      BadKey{"rho_below",
                             {{"correlation_m_I", "[0, 0, -1.2, 0, 0]"}},
                             "uncertainty.correlation_m_I",
                             "in (-1, 1)"},
                      BadKey{"unknown_distribution",
                             {{"distribution_I", "\"lognormal\""}},
                             "uncertainty.distribution_I",
                             "uniform"}),
    [](const ::testing::TestParamInfo<BadKey>& info) { return std::string(info.param.name); });

TEST(DistributionSampler, RefusesInvalidParametersGivenInCode) {
  UncertaintyConfig u;
  u.side = BoundSide::kOneSided;
  u.dist_m.kind = uq::MarginalKind::kTriangular;
  u.dist_m.mode[2] = -0.5;
  EXPECT_THROW(Sampler(SamplingDesign::kRandom, u, 10, 1), std::invalid_argument);
  UncertaintyConfig v;
  v.correlation_m_I[1] = 1.0;
  EXPECT_THROW(Sampler(SamplingDesign::kRandom, v, 10, 1), std::invalid_argument);
  UncertaintyConfig w;
  w.dist_I.kind = uq::MarginalKind::kTruncatedNormal;
  w.dist_I.sd[0] = 0.0;
  EXPECT_THROW(Sampler(SamplingDesign::kRandom, w, 10, 1), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// A campaign with distributions: the same file on 1 and 2 threads; bad study exit 2

std::string distributed_study_text() {
  std::string t = paper_text();
  t = with_key(t, "uncertainty", "distribution_m", "\"truncated_normal\"");
  t = with_key(t, "uncertainty", "sd_m", "0.5");
  t = with_key(t, "uncertainty", "distribution_I", "\"truncated_normal\"");
  t = with_key(t, "uncertainty", "sd_I", "0.5");
  t = with_key(t, "uncertainty", "distribution_d", "\"triangular\"");
  t = with_key(t, "uncertainty", "mode_d", "0.5");
  t = with_key(t, "uncertainty", "correlation_m_I", "0.8");
  return t;
}

TEST_F(CampaignTest, DistributedCampaignIsTheSameFileOnOneAndTwoThreads) {
  const std::string study =
      study_file("distributed", with_key(distributed_study_text(), "campaign", "design", "\"lhs\""));
  const std::string one = path("t1.h5"), two = path("t2.h5");
  const Outcome r1 =
      run({"campaign", study, "--samples", "12", "--quiet", "--no-search", "--threads", "1", "--out", one});
  ASSERT_EQ(r1.exit_code, 0) << r1.all();
  const Outcome r2 =
      run({"campaign", study, "--samples", "12", "--quiet", "--no-search", "--threads", "2", "--out", two});
  ASSERT_EQ(r2.exit_code, 0) << r2.all();
  expect_same_campaign(one, two);
  const auto data = read_datasets(one);
  ASSERT_TRUE(data.count("uncertainty/sd_m")) << "the parameters used are stored";
  EXPECT_FALSE(data.count("uncertainty/mode_m"));
  EXPECT_TRUE(data.count("uncertainty/correlation_m_I"));
}

TEST_F(CampaignTest, ABadDistributionExitsTwoNamingFileAndKey) {
  const std::string study =
      study_file("bad_rho", with_key(paper_text(), "uncertainty", "correlation_m_I", "[0, 1, 0, 0, 0]"));
  const Outcome o = run({"campaign", study, "--samples", "4", "--quiet", "--out", path("x.h5")});
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find(study), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("uncertainty.correlation_m_I"), std::string::npos) << o.all();
  EXPECT_FALSE(fs::exists(path("x.h5")));
}

TEST_F(CampaignTest, SensitivityRefusesACorrelatedStudyBeforeAnySimulation) {
  // Saltelli's estimators assume independent inputs (src/uq/README.md, "Who reads the distribution").
  const std::string study = study_file("correlated", distributed_study_text());
  const Outcome o = run({"sensitivity", study, "--samples", "4", "--quiet", "--out", path("s.h5")});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("correlation_m_I"), std::string::npos) << o.all();
  EXPECT_FALSE(fs::exists(path("s.h5")));
}

} // namespace
} // namespace bipedmc
