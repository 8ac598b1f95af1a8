// Implementation factors ([implementation_uncertainty], issue #14): sampled as further
// dimensions of the campaign's design, stored with names and units, bit-identical across
// threads, shards + merge and resume, replayed exactly; a factor-free campaign is the campaign
// of before, bit for bit; bad ranges refused with the key named.
#include <cstring>
#include <set>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include <nlohmann/json.hpp>

#include "campaign/campaign_data.hpp"
#include "campaign/sample_evaluation.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {
namespace {

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

UncertaintyConfig box_with_factors() {
  UncertaintyConfig u; // the default box: m, I 0.4, l, d 0.1 symmetric
  u.factors.range[kFactorControlRate] = {500.0, 5000.0};
  u.factors.range[kFactorDelay] = {0.0, 1.0};
  u.factors.range[kFactorTorqueLimitScale] = {0.8, 1.5};
  return u;
}

// ---------------------------------------------------------------------------------------
// The sampler

TEST(ImplementationFactorSampling, NoFactorLeavesTheDesignAsBefore) {
  // With no factor varied the sampler has no factor dimension and every value is NaN.
  const Sampler s(SamplingDesign::kLatinHypercube, UncertaintyConfig{}, 16, 3);
  EXPECT_EQ(s.factor_dimensions(), 0);
  for (double x : s.factor_values(5))
    EXPECT_TRUE(std::isnan(x));
}

TEST(ImplementationFactorSampling, AddingFactorsChangesNoCoordinateExceptForCorners) {
  // Factors are keyed as coordinates 26 + f: the 26 values of random, lhs and sobol points do
  // not depend on them (the corners' two-level array gains columns, and then changes).
  for (SamplingDesign design :
       {SamplingDesign::kRandom, SamplingDesign::kLatinHypercube, SamplingDesign::kSobol}) {
    const Sampler plain(design, UncertaintyConfig{}, 32, 7), with(design, box_with_factors(), 32, 7);
    ASSERT_EQ(with.factor_dimensions(), 3);
    for (long i = 0; i < 32; ++i) {
      const auto a = plain.sample(i), b = with.sample(i);
      for (int c = 0; c < kNumSampled; ++c)
        ASSERT_EQ(bits(a[static_cast<size_t>(c)]), bits(b[static_cast<size_t>(c)]))
            << to_string(design) << " sample " << i << " " << kSampledNames[static_cast<size_t>(c)];
    }
  }
}

TEST(ImplementationFactorSampling, LatinHypercubeOnePerStratumAndLogSpacing) {
  const long n = 64;
  const UncertaintyConfig u = box_with_factors();
  const Sampler s(SamplingDesign::kLatinHypercube, u, n, 20261215);
  ASSERT_EQ(s.varied_factors(),
            (std::vector<int>{kFactorControlRate, kFactorDelay, kFactorTorqueLimitScale}));
  std::vector<std::vector<int>> hits(3, std::vector<int>(static_cast<size_t>(n), 0));
  for (long i = 0; i < n; ++i) {
    double unit[3];
    s.factor_unit_point(i, unit);
    const FactorValues f = s.factor_values(i);
    for (int j = 0; j < 3; ++j) {
      ASSERT_GE(unit[j], 0.0);
      ASSERT_LT(unit[j], 1.0);
      ++hits[static_cast<size_t>(j)][static_cast<size_t>(std::floor(unit[j] * static_cast<double>(n)))];
    }
    // The rate is log-uniform: ln f = ln lo + u (ln hi - ln lo); the others linear.
    const double rate = f[kFactorControlRate];
    ASSERT_GE(rate, 500.0);
    ASSERT_LE(rate, 5000.0);
    EXPECT_NEAR((std::log(rate) - std::log(500.0)) / (std::log(5000.0) - std::log(500.0)), unit[0], 1e-12);
    EXPECT_NEAR(f[kFactorDelay], unit[1], 1e-15);
    EXPECT_NEAR(f[kFactorTorqueLimitScale], 0.8 + 0.7 * unit[2], 1e-15);
    EXPECT_TRUE(std::isnan(f[kFactorGroundMu]));
  }
  for (int j = 0; j < 3; ++j)
    for (long p = 0; p < n; ++p)
      EXPECT_EQ(hits[static_cast<size_t>(j)][static_cast<size_t>(p)], 1)
          << "factor " << j << " stratum " << p;
  // Half of the log-uniform rates lie below the geometric mean sqrt(500 * 5000) = 1581 Hz (LHS:
  // exactly n / 2 strata below u = 1/2).
  int below = 0;
  for (long i = 0; i < n; ++i)
    below += s.factor_values(i)[kFactorControlRate] < std::sqrt(500.0 * 5000.0);
  EXPECT_EQ(below, n / 2);
}

TEST(ImplementationFactorSampling, SobolAndRandomStayInRangeAndCornersHitTheEnds) {
  const UncertaintyConfig u = box_with_factors();
  for (SamplingDesign design : {SamplingDesign::kRandom, SamplingDesign::kSobol}) {
    const Sampler s(design, u, 128, 5);
    for (long i = 0; i < 128; ++i) {
      const FactorValues f = s.factor_values(i);
      EXPECT_TRUE(f[kFactorControlRate] >= 500.0 && f[kFactorControlRate] <= 5000.0);
      EXPECT_TRUE(f[kFactorDelay] >= 0.0 && f[kFactorDelay] <= 1.0);
    }
  }
  // Corners: every factor exactly at lo or hi, each end on half of the 2^(k + 3) rows.
  UncertaintyConfig small;
  small.bound = {Vec5::Zero(), Vec5::Zero(), Vec5::Zero(), Vec5::Zero()};
  small.bound.m[0] = 0.1; // k = 1 coordinate + 3 factors: the full factorial of 16 rows
  small.factors = u.factors;
  const Sampler c(SamplingDesign::kCorners, small, 16, 1);
  std::array<int, 3> high{};
  std::set<std::vector<std::uint64_t>> rows;
  for (long i = 0; i < 16; ++i) {
    const FactorValues f = c.factor_values(i);
    const auto v = c.sample(i);
    EXPECT_TRUE(f[kFactorControlRate] == 500.0 || f[kFactorControlRate] == 5000.0) << f[kFactorControlRate];
    EXPECT_TRUE(f[kFactorDelay] == 0.0 || f[kFactorDelay] == 1.0);
    EXPECT_TRUE(f[kFactorTorqueLimitScale] == 0.8 || f[kFactorTorqueLimitScale] == 1.5);
    high[0] += f[kFactorControlRate] == 5000.0;
    high[1] += f[kFactorDelay] == 1.0;
    high[2] += f[kFactorTorqueLimitScale] == 1.5;
    rows.insert(
        {bits(v[0]), bits(f[kFactorControlRate]), bits(f[kFactorDelay]), bits(f[kFactorTorqueLimitScale])});
  }
  EXPECT_EQ(high, (std::array<int, 3>{8, 8, 8}));
  EXPECT_EQ(rows.size(), 16u) << "the full factorial over the coordinate and the three factors";
}

TEST(ImplementationFactorSampling, FactorsApplyToTheImplementation) {
  ImplementationConfig c;
  c.control_rate = 2000.0;
  c.torque_limit << 0, 10, 20, 30, 40, 50;
  FactorValues f = no_factors();
  EXPECT_EQ(bits(with_factors(c, f).control_rate), bits(2000.0));
  f[kFactorControlRate] = 700.0;
  f[kFactorTorqueLimitScale] = 0.5;
  const ImplementationConfig a = with_factors(c, f);
  EXPECT_EQ(a.control_rate, 700.0);
  EXPECT_EQ(a.torque_limit[1], 5.0);
  EXPECT_EQ(a.torque_limit[5], 25.0);
  EXPECT_EQ(a.torque_limit[0], 0.0); // the passive rear ankle stays unlimited (unused)
  EXPECT_EQ(a.delay, 0.0);
  // Sensing factors: 2^bits counts on every link, both noise levels scaled.
  c.noise_theta.setConstant(1e-4);
  c.noise_theta_dot << 1, 2, 3, 4, 5;
  f[kFactorEncoderBits] = 14.0;
  f[kFactorNoiseScale] = 2.0;
  const ImplementationConfig b = with_factors(c, f);
  for (int k = 0; k < kNumLinks; ++k) {
    EXPECT_EQ(b.encoder_counts[k], 16384.0);
    EXPECT_EQ(b.noise_theta[k], 2e-4);
    EXPECT_EQ(b.noise_theta_dot[k], 2.0 * (k + 1));
  }
}

// ---------------------------------------------------------------------------------------
// Study files

TEST(ImplementationFactorStudy, BadRangesAreRefusedWithTheKeyNamed) {
  const std::string base = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
  struct Case {
    std::string section, key, value, message;
    std::string extra_section = "", extra_key = "", extra_value = "";
  };
  const std::vector<Case> cases = {
      {"implementation_uncertainty", "control_rate", "[5000, 500]", "must be [lo, hi] with lo <= hi"},
      {"implementation_uncertainty", "control_rate", "[0, 5000]", "needs lo > 0"},
      {"implementation_uncertainty", "control_rate", "[5, 5000]", "longer than reference.duration"},
      {"implementation_uncertainty", "control_rate", "[2000, 2000]", "does not vary the factor"},
      {"implementation_uncertainty", "delay", "[0, 11]", "must be in [0, 10]"},
      {"implementation_uncertainty", "delay", "[0, 1]", "needs sampled-data control"},
      {"implementation_uncertainty", "actuator_lag", "[0, 0.001]", "needs sampled-data control"},
      {"implementation_uncertainty", "ground_mu", "[0, 1]", "needs lo > 0"},
      {"implementation_uncertainty", "torque_limit_scale", "[0.5, 2]",
       "implementation.torque_limit, which is 0"},
      {"implementation_uncertainty", "torque_limit_scale", "[0, 2]", "must be in (0, 100]"},
      {"implementation_uncertainty", "joint_viscous_scale", "[0.5, 2]", "implementation.joint_viscous"},
      {"implementation_uncertainty", "joint_coulomb_scale", "[0.5, 2]", "implementation.joint_coulomb"},
      {"implementation_uncertainty", "control_rate_spacing", "\"cubic\"", "control_rate_spacing"},
      {"implementation_uncertainty", "encoder_bits", "[12, 17]", "needs sampled-data control"},
      {"implementation_uncertainty", "encoder_bits", "[12, 50]", "must be in [0, 48]"},
      {"implementation_uncertainty", "noise_scale", "[0.5, 2]",
       "noise_theta and noise_theta_dot, which is 0"},
  };
  for (const Case& c : cases) {
    const std::string text = with_key(base, c.section, c.key, c.value);
    try {
      (void)parse_study(text, "bad.toml");
      ADD_FAILURE() << c.key << " = " << c.value << " was accepted";
    } catch (const StudyError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.toml"), std::string::npos) << what;
      EXPECT_NE(what.find(c.section + "." + c.key), std::string::npos) << what;
      EXPECT_NE(what.find(c.message), std::string::npos) << what;
    }
  }
  // Accepted: a delay range with a varied control rate (no fixed implementation.control_rate).
  const std::string ok = with_key(with_key(base, "implementation_uncertainty", "control_rate", "[500, 5000]"),
                                  "implementation_uncertainty", "delay", "[0, 1]");
  const StudyConfig s = parse_study(ok, "ok.toml");
  EXPECT_TRUE(s.uncertainty.factors.range[kFactorDelay].varied());
  EXPECT_TRUE(s.uncertainty.factors.control_rate_log);
}

TEST_F(CampaignTest, TheCliRefusesABadFactorRangeWithExitTwo) {
  const std::string study =
      study_file("factors_bad", with_key(paper_text(), "implementation_uncertainty", "delay", "[0, 2]"));
  const Outcome o = run({"campaign", study, "--samples", "2", "--quiet", "--out", path("c.h5")});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("implementation_uncertainty.delay"), std::string::npos) << o.all();
  EXPECT_FALSE(fs::exists(path("c.h5")));
}

// ---------------------------------------------------------------------------------------
// Campaigns end to end

/// The paper's study (tolerances 1e-8: cheap) sampled at 2.5 - 5 kHz, with a delay and torque
/// limits scaled (the paper's case holds there: every sample ends ok, so every row can be replayed).
std::string factor_text(const std::string& design) {
  std::string t = paper_text();
  t = with_key(t, "integrator", "abs_tol", "1e-8");
  t = with_key(t, "integrator", "rel_tol", "1e-8");
  t = with_key(t, "campaign", "design", "\"" + design + "\"");
  t = with_key(t, "campaign", "block", "4");
  t = with_key(t, "implementation", "torque_limit", "[0, 400, 400, 400, 400, 400]");
  t = with_key(t, "implementation_uncertainty", "control_rate", "[2500, 5000]");
  t = with_key(t, "implementation_uncertainty", "delay", "[0, 0.3]");
  t = with_key(t, "implementation_uncertainty", "torque_limit_scale", "[0.8, 1.5]");
  // Sensing factors too (fine enough that every sample ends ok): the noise of sample i comes
  // from its own stream, so threads, shards, resume and replay must still agree bit for bit.
  // (The sensing keys are checked against implementation.control_rate; every sample's rate is
  // the factor's.)
  t = with_key(t, "implementation", "control_rate", "5000");
  t = with_key(t, "implementation", "noise_theta", "[1e-7, 1e-7, 1e-7, 1e-7, 1e-7]");
  t = with_key(t, "implementation_uncertainty", "encoder_bits", "[22, 24]");
  t = with_key(t, "implementation_uncertainty", "noise_scale", "[0.5, 2]");
  return t;
}

TEST_F(CampaignTest, AFactorFreeCampaignIsTheCampaignOfBefore) {
  // The section given with its defaults (nothing varied) writes the same datasets as the study
  // without it: no /samples/implementation_factors, every row bit for bit.
  std::string base =
      with_key(with_key(paper_text(), "integrator", "abs_tol", "1e-8"), "integrator", "rel_tol", "1e-8");
  std::string with_defaults = with_key(base, "implementation_uncertainty", "control_rate", "[0, 0]");
  with_defaults = with_key(with_defaults, "implementation_uncertainty", "torque_limit_scale", "1");
  const std::string a = path("a.h5"), b = path("b.h5");
  const Outcome ra = run({"campaign", study_file("ff_base", base), "--samples", "6", "--quiet", "--out", a});
  const Outcome rb =
      run({"campaign", study_file("ff_defaults", with_defaults), "--samples", "6", "--quiet", "--out", b});
  ASSERT_TRUE(ra.exit_code == 0 || ra.exit_code == 1) << ra.all();
  ASSERT_TRUE(rb.exit_code == 0 || rb.exit_code == 1) << rb.all();
  const auto da = read_datasets(a), db = read_datasets(b);
  EXPECT_EQ(da.count("samples/implementation_factors"), 0u);
  ASSERT_EQ(da.size(), db.size());
  for (const auto& [name, x] : da) {
    if (name == kWallTimeDataset) continue;
    ASSERT_TRUE(db.count(name)) << name;
    EXPECT_TRUE(x.bytes == db.at(name).bytes) << name << " differs";
  }
}

class FactorCampaign : public CampaignTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(FactorCampaign, ThreadsShardsMergeResumeAndReplayAgree) {
  const std::string design = GetParam();
  const std::string study = study_file("factors_" + design, factor_text(design));
  const long n = 12;
  const Args base{"campaign", study, "--samples", std::to_string(n), "--quiet"};
  auto with = [&](Args extra) {
    Args a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const std::string one = path("t1.h5"), two = path("t2.h5");
  const Outcome r1 = run(with({"--threads", "1", "--out", one}));
  ASSERT_TRUE(r1.exit_code == 0 || r1.exit_code == 1) << r1.all();
  const Outcome r2 = run(with({"--threads", "2", "--out", two}));
  ASSERT_TRUE(r2.exit_code == 0 || r2.exit_code == 1) << r2.all();
  expect_same_campaign(one, two);

  // The factor columns: names, units, values in their ranges; the rate is what the samples ran.
  const CampaignData d = load_campaign(one);
  ASSERT_EQ(d.factor_ids, (std::vector<int>{kFactorControlRate, kFactorDelay, kFactorTorqueLimitScale,
                                            kFactorEncoderBits, kFactorNoiseScale}));
  {
    const H5File f = H5File::open(one);
    const H5Dataset set = f.root().open_dataset("samples/implementation_factors");
    EXPECT_EQ(set.shape(), (std::vector<hsize_t>{static_cast<hsize_t>(n), 5}));
    EXPECT_EQ(set.read_strings_attribute("columns"),
              (std::vector<std::string>{"control_rate", "delay", "torque_limit_scale", "encoder_bits",
                                        "noise_scale"}));
    EXPECT_EQ(set.read_strings_attribute("units"),
              (std::vector<std::string>{"Hz", "periods", "1", "bits", "1"}));
    EXPECT_EQ(set.read_strings_attribute("spacing"),
              (std::vector<std::string>{"log", "linear", "linear", "linear", "linear"}));
  }
  const Sampler sampler(d.study.campaign.design, d.study.uncertainty, d.n, d.id.seed);
  for (long i = 0; i < n; ++i) {
    const FactorValues f = d.factor_values(i), g = sampler.factor_values(i);
    for (int k = 0; k < kNumFactors; ++k)
      EXPECT_EQ(bits(f[static_cast<size_t>(k)]), bits(g[static_cast<size_t>(k)]))
          << "sample " << i << " " << k;
    EXPECT_TRUE(f[kFactorControlRate] >= 2500.0 && f[kFactorControlRate] <= 5000.0);
  }
  // The factors change the result: sample 0 run without them differs from its row.
  {
    std::string message;
    const SampleMetrics plain = evaluate_sample(d.study, d.study.uncertainty, d.sample(0), message);
    const SampleMetrics row = d.sample_metrics(0);
    EXPECT_NE(bits(plain.at(kMaxAbsE, 0)), bits(row.at(kMaxAbsE, 0))) << "the factors were not applied";
    // With the sample's own sensing stream (campaign seed, sample 0): the noise of the row.
    const SampleMetrics again = evaluate_sample(d.study, d.study.uncertainty, d.sample(0), d.factor_values(0),
                                                message, nullptr, SensingStream{d.id.seed, 0});
    EXPECT_EQ(bits(again.at(kMaxAbsE, 0)), bits(row.at(kMaxAbsE, 0)));
  }

  // Shards side by side, merged: the unsharded file.
  const std::string s0 = path("s0.h5"), s1 = path("s1.h5"), merged = path("merged.h5");
  const Child c0 = start(with({"--threads", "1", "--shard", "0/2", "--out", s0}));
  const Child c1 = start(with({"--threads", "1", "--shard", "1/2", "--out", s1}));
  const Outcome o0 = finish(c0), o1 = finish(c1);
  ASSERT_TRUE(o0.exit_code == 0 || o0.exit_code == 1) << o0.all();
  ASSERT_TRUE(o1.exit_code == 0 || o1.exit_code == 1) << o1.all();
  expect_rows_of(one, s0);
  const Outcome m = run({"merge", merged, s0, s1});
  ASSERT_TRUE(m.exit_code == 0 || m.exit_code == 1) << m.all();
  expect_same_campaign(one, merged);

  // A shard of other factor settings is not merged.
  const std::string other_study =
      study_file("factors_other_" + design,
                 with_key(factor_text(design), "implementation_uncertainty", "control_rate", "[2600, 5000]"));
  const std::string s1b = path("s1b.h5");
  const Outcome ob = run({"campaign", other_study, "--samples", std::to_string(n), "--quiet", "--threads",
                          "1", "--shard", "1/2", "--out", s1b});
  ASSERT_TRUE(ob.exit_code == 0 || ob.exit_code == 1) << ob.all();
  const Outcome bad = run({"merge", path("bad.h5"), s0, s1b});
  EXPECT_EQ(bad.exit_code, 2) << bad.all();
  EXPECT_NE(bad.err.find("not shards of the same campaign"), std::string::npos) << bad.all();

  // Replay of every ok sample from the file: the row, bit for bit, with its factors recorded.
  int replayed = 0;
  for (long i = 0; i < n && replayed < 2; ++i) {
    if (d.status[static_cast<size_t>(i)] != 0) continue;
    ++replayed;
    const std::string sim = path("replay" + std::to_string(i) + ".h5");
    const Outcome o = run({"simulate", "--from", one, "--sample", std::to_string(i), "--out", sim});
    ASSERT_EQ(o.exit_code, 0) << o.all();
    EXPECT_NE(o.out.find("factor          control_rate = "), std::string::npos) << o.all();
    const H5File f = H5File::open(sim);
    const H5Group root = f.root();
    const std::vector<double> values = root.read_doubles_attribute("replay_factor_values");
    ASSERT_EQ(values.size(), 5u);
    EXPECT_EQ(bits(values[0]), bits(d.factor_values(i)[kFactorControlRate]));
    const H5Array<double> e = root.read_doubles("trajectory/e");
    for (size_t col = 0; col < 3; ++col) {
      double mx = 0.0;
      for (size_t k = 0; k < e.rows(); ++k)
        mx = std::max(mx, std::abs(e(k, col)));
      EXPECT_EQ(bits(mx), bits(d.at(kMaxAbsE, i, static_cast<int>(col)))) << "sample " << i << " col " << col;
    }
  }
  EXPECT_GT(replayed, 0) << "no ok sample to replay";
}

INSTANTIATE_TEST_SUITE_P(Designs, FactorCampaign, ::testing::Values("lhs", "sobol"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param);
                         });

TEST_F(CampaignTest, TwoMpiRanksWriteTheSingleProcessFactorFile) {
#ifndef BIPEDMC_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#else
  // The workers draw the factors from their own sampler of the study (tests/test_mpi.cpp's mpirun).
  const std::string study = study_file("factors_mpi", factor_text("lhs"));
  const std::string one = path("one.h5"), mpi = path("mpi.h5");
  ASSERT_LE(run({"campaign", study, "--samples", "12", "--threads", "1", "--quiet", "--out", one}).exit_code,
            1);
  const Args mpirun{BIPEDMC_MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-n", "2"};
  const Outcome o =
      finish(bipedmc::start({"campaign", study, "--samples", "12", "--threads", "1", "--quiet", "--out", mpi},
                            dir_ / "mpi_run", mpirun));
  ASSERT_LE(o.exit_code, 1) << o.all();
  expect_same_campaign(one, mpi);
#endif
}

TEST_F(CampaignTest, ResumeOfAnInterruptedFactorCampaignGivesTheUninterruptedFile) {
  // The file made partial by hand (the last four samples set back to pending, as a run killed
  // there leaves them: their rows are written again) and resumed.
  const std::string study = study_file("factors_resume", factor_text("random"));
  const std::string full = path("full.h5"), part = path("part.h5");
  const Args base{"campaign", study, "--samples", "8", "--quiet", "--threads", "2"};
  Args a = base, b = base;
  a.insert(a.end(), {"--out", full});
  b.insert(b.end(), {"--out", part});
  ASSERT_LE(run(a).exit_code, 1);
  ASSERT_LE(run(b).exit_code, 1);
  {
    H5File f = H5File::open(part, H5File::Access::kReadWrite);
    H5Group root = f.root();
    std::vector<std::int64_t> pending(4, kStatusPending);
    root.open_dataset("samples/status").write_rows(4, pending.data(), 4, 1);
    root.write_int_attribute("complete", 0);
    f.flush();
  }
  ASSERT_EQ(done_of(status_of(part)), 4);
  Args r = b;
  r.push_back("--resume");
  const Outcome o = run(r);
  ASSERT_LE(o.exit_code, 1) << o.all();
  EXPECT_EQ(done_of(status_of(part)), 8);
  expect_same_campaign(full, part);
}

TEST_F(CampaignTest, ReportListsTheFactorRangesAndRanksThem) {
  const std::string study = study_file("factors_report", factor_text("lhs"));
  const std::string c = path("c.h5");
  ASSERT_LE(run({"campaign", study, "--samples", "48", "--quiet", "--threads", "2", "--out", c}).exit_code,
            1);
  const Outcome o = run({"report", c, "--no-search"});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  const std::string text = slurp(path("c.report.md"));
  EXPECT_NE(text.find("**Implementation factors**"), std::string::npos) << text;
  EXPECT_NE(text.find("control_rate in [2500, 5000] Hz (log-uniform)"), std::string::npos) << text;
  EXPECT_NE(text.find("torque_limit_scale in [0.8, 1.5] 1"), std::string::npos) << text;
  EXPECT_NE(text.find("except the implementation factors above, drawn per sample"), std::string::npos)
      << text;
  // The sensitivity ranks the factors beside the box's 20 coordinates (48 samples, PRCC needs 25 + 3).
  const nlohmann::json j = nlohmann::json::parse(slurp(path("c.report.json")));
  const nlohmann::json& prcc = j.at("sensitivity").at("max_abs_e_x_h").at("prcc");
  EXPECT_TRUE(prcc.contains("control_rate")) << prcc.dump();
  EXPECT_TRUE(prcc.contains("torque_limit_scale")) << prcc.dump();
  EXPECT_TRUE(prcc.contains("encoder_bits")) << prcc.dump();
  EXPECT_EQ(prcc.size(), 25u) << prcc.dump();
}

} // namespace
} // namespace bipedmc
