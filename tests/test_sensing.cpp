// Sensing of the sampled-data controller (src/sim/implementation.md, "Sensing"): no noise and
// no encoder is the unsensed loop bit for bit; the noise is a pure function of (seed, sample,
// instant, channel) with the configured mean and standard deviation; an encoder's error is at
// most half a count and vanishes with the resolution; the differenced velocity has first-order
// error in the period and its filter is the exact discretization; a campaign with noise is
// bit-identical on 1 and 2 threads and in 2 merged shards; bad settings are refused by key.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "campaign/sample_evaluation.hpp"
#include "campaign_test_util.hpp"
#include "io/study_file.hpp"
#include "sim/sensor.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {
namespace {

constexpr double kPi = 3.14159265358979323846;

StudyConfig paper_at(double rate) {
  StudyConfig st = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml");
  st.implementation.control_rate = rate;
  return st;
}

void expect_same_series(const SimulationResult& a, const SimulationResult& b) {
  ASSERT_EQ(a.t.size(), b.t.size());
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.theta_dot, b.theta_dot);
  EXPECT_EQ(a.theta_ddot, b.theta_ddot);
  EXPECT_EQ(a.T, b.T);
  EXPECT_EQ(a.tau, b.tau);
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.e, b.e);
  EXPECT_EQ(a.s, b.s);
  EXPECT_EQ(a.grf_rear, b.grf_rear);
  EXPECT_EQ(a.grf_front, b.grf_front);
  EXPECT_EQ(a.mu_required, b.mu_required);
  EXPECT_EQ(a.delta_D, b.delta_D);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);
}

double max_abs_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// ---------------------------------------------------------------------------------------
// Off is off.

TEST(Sensing, ZeroNoiseAndNoEncoderIsTheUnsensedLoopBitForBit) {
  const StudyConfig plain = paper_at(5000.0);
  StudyConfig zero = plain;
  zero.implementation.encoder_counts = Vec5::Zero();
  zero.implementation.noise_theta = Vec5::Zero();
  zero.implementation.noise_theta_dot = Vec5::Zero();
  zero.implementation.velocity = SensedVelocity::kMeasured;
  EXPECT_FALSE(zero.implementation.sensing());
  const SimulationResult a = simulate(plain), b = simulate(zero, SensingStream{12345, 7});
  ASSERT_EQ(a.status, SimStatus::kOk) << a.message;
  expect_same_series(a, b);
  // ... and the zero settings parsed from a file too.
  const std::string text = "[reference]\nduration = 0.1\n[implementation]\ncontrol_rate = 5000\n"
                           "encoder_counts = 0\nnoise_theta = [0, 0, 0, 0, 0]\nnoise_theta_dot = 0\n"
                           "velocity = \"measured\"\nvelocity_filter = 0\n";
  EXPECT_FALSE(parse_study(text, "zero.toml").implementation.sensing());

  // The sensor with every channel exact returns the true values themselves.
  ImplementationConfig c;
  c.control_rate = 5000.0;
  Sensor sensor(c, SensingStream{1, 2});
  const Vec5 theta(0.1, -0.2, 0.3, 1.4, -2.5), theta_dot(1, 2, 3, 4, 5);
  const Measurement m = sensor.measure(3, theta, theta_dot);
  EXPECT_TRUE(m.theta_exact && m.theta_dot_exact);
  EXPECT_EQ(m.theta, theta);
  EXPECT_EQ(m.theta_dot, theta_dot);

  // A sensing effect on does change the run (the test above could not pass by accident).
  StudyConfig noisy = plain;
  noisy.implementation.noise_theta = Vec5::Constant(1e-4);
  const SimulationResult n = simulate(noisy, SensingStream{1, 0});
  EXPECT_GT(max_abs_difference(n.T, a.T), 0.0);
}

// ---------------------------------------------------------------------------------------
// The noise.

/// Mean and standard deviation (n - 1) of xs.
std::pair<double, double> mean_sd(const std::vector<double>& xs) {
  const double n = static_cast<double>(xs.size());
  const double mean = std::accumulate(xs.begin(), xs.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : xs)
    ss += (x - mean) * (x - mean);
  return {mean, std::sqrt(ss / (n - 1.0))};
}

TEST(Sensing, NormalDeviatesHaveMeanZeroAndUnitVariance) {
  // n draws of N(0, 1): the mean has sd 1/sqrt(n), the sample sd about 1/sqrt(2n), the
  // fraction beyond 2 sd sqrt(p (1 - p) / n), p = 0.0455: 5-sigma bounds on each.
  const int n = 200000;
  for (int channel : {0, 7}) {
    std::vector<double> z(static_cast<size_t>(n));
    long beyond2 = 0;
    for (int j = 0; j < n; ++j) {
      z[static_cast<size_t>(j)] =
          sensing_normal(SensingStream{20261213, 5}, static_cast<std::uint64_t>(j), channel);
      beyond2 += std::abs(z[static_cast<size_t>(j)]) > 2.0;
    }
    const auto [mean, sd] = mean_sd(z);
    EXPECT_LT(std::abs(mean), 5.0 / std::sqrt(n)) << "channel " << channel;
    EXPECT_LT(std::abs(sd - 1.0), 5.0 / std::sqrt(2.0 * n)) << "channel " << channel;
    const double p = std::erfc(2.0 / std::sqrt(2.0));
    EXPECT_LT(std::abs(static_cast<double>(beyond2) / n - p), 5.0 * std::sqrt(p * (1 - p) / n));
    EXPECT_TRUE(
        std::all_of(z.begin(), z.end(), [](double x) { return std::isfinite(x) && std::abs(x) < 9.0; }));
  }
  // Two channels of one instant, and two samples, are uncorrelated: |r| < 5 / sqrt(n).
  const int m = 50000;
  double r01 = 0.0, rs = 0.0;
  for (int j = 0; j < m; ++j) {
    const auto u = static_cast<std::uint64_t>(j);
    r01 += sensing_normal({1, 0}, u, 0) * sensing_normal({1, 0}, u, 1);
    rs += sensing_normal({1, 0}, u, 0) * sensing_normal({1, 1}, u, 0);
  }
  EXPECT_LT(std::abs(r01 / m), 5.0 / std::sqrt(m));
  EXPECT_LT(std::abs(rs / m), 5.0 / std::sqrt(m));
}

TEST(Sensing, LongRunNoiseMatchesTheConfiguredSdPerChannel) {
  // One run of the sensors over n control instants, a different sd per channel.
  ImplementationConfig c;
  c.control_rate = 5000.0;
  c.noise_theta = Vec5(1e-4, 2e-4, 5e-4, 1e-3, 3e-3);
  c.noise_theta_dot = Vec5(0.01, 0.02, 0.05, 0.1, 0.3);
  Sensor sensor(c, SensingStream{20261213, 3});
  const int n = 20000;
  const Vec5 theta(0.2, -0.1, 0.05, 2.9, -2.8), theta_dot(0.5, -1.5, 0.0, 2.0, 1.0);
  std::vector<std::vector<double>> err(10, std::vector<double>(static_cast<size_t>(n)));
  for (int j = 0; j < n; ++j) {
    const Measurement m = sensor.measure(j, theta, theta_dot);
    for (int i = 0; i < 5; ++i) {
      err[static_cast<size_t>(i)][static_cast<size_t>(j)] = m.theta[i] - theta[i];
      err[static_cast<size_t>(5 + i)][static_cast<size_t>(j)] = m.theta_dot[i] - theta_dot[i];
    }
  }
  for (int k = 0; k < 10; ++k) {
    const double sigma = k < 5 ? c.noise_theta[k] : c.noise_theta_dot[k - 5];
    const auto [mean, sd] = mean_sd(err[static_cast<size_t>(k)]);
    EXPECT_LT(std::abs(mean), 5.0 * sigma / std::sqrt(n)) << "channel " << k;
    EXPECT_LT(std::abs(sd / sigma - 1.0), 5.0 / std::sqrt(2.0 * n)) << "channel " << k;
  }
}

TEST(Sensing, NoiseIsAPureFunctionOfSeedSampleInstantChannel) {
  // The same values whatever the order of evaluation.
  struct Key {
    std::uint64_t seed, sample, j;
    int channel;
  };
  std::vector<Key> keys;
  for (std::uint64_t s : {0ULL, 1ULL, 99ULL})
    for (std::uint64_t j = 0; j < 40; ++j)
      for (int c = 0; c < kSensingChannels; ++c)
        keys.push_back({20261213, s, j, c});
  std::vector<double> forward;
  for (const Key& k : keys)
    forward.push_back(sensing_normal({k.seed, k.sample}, k.j, k.channel));
  std::vector<size_t> order(keys.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  for (size_t q : order) {
    const Key& k = keys[q];
    EXPECT_EQ(sensing_normal({k.seed, k.sample}, k.j, k.channel), forward[q]);
  }
  // Distinct keys give distinct values (a collision of 53-bit values would be a bug).
  std::vector<double> sorted = forward;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  EXPECT_NE(sensing_normal({1, 0}, 0, 0), sensing_normal({2, 0}, 0, 0));

  // A sensor that starts at instant 50 reads what the one that ran from 0 reads there.
  ImplementationConfig c;
  c.control_rate = 2000.0;
  c.noise_theta = Vec5::Constant(1e-3);
  c.noise_theta_dot = Vec5::Constant(1e-2);
  c.encoder_counts = Vec5::Constant(4096);
  const Vec5 theta(0.2, -0.1, 0.05, 2.9, -2.8), theta_dot(0.5, -1.5, 0.0, 2.0, 1.0);
  Sensor all(c, {5, 6}), late(c, {5, 6});
  Measurement m50;
  for (int j = 0; j <= 50; ++j)
    m50 = all.measure(j, theta, theta_dot);
  const Measurement alone = late.measure(50, theta, theta_dot);
  EXPECT_EQ(alone.theta, m50.theta);
  EXPECT_EQ(alone.theta_dot, m50.theta_dot);
}

// ---------------------------------------------------------------------------------------
// Encoders.

TEST(Sensing, EncoderErrorIsAtMostHalfACount) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (double counts : {4096.0, 16384.0, 131072.0, 1000.0, 3.0}) {
    const double q = 2.0 * kPi / counts;
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double x = angle(rng);
      const double r = quantize_angle(x, counts);
      // The reading is a whole number of counts, within half a count (and rounding) of x.
      EXPECT_EQ(r, std::round(r / q) * q);
      EXPECT_LE(std::abs(r - x), 0.5 * q + 4e-16 * (1.0 + std::abs(x)))
          << "x = " << x << ", counts " << counts;
      worst = std::max(worst, std::abs(r - x));
    }
    EXPECT_GT(worst, 0.49 * q) << "the bound is attained"; // the test can fail the other way too
  }
  EXPECT_EQ(quantize_angle(0.3, 0.0), 0.3);
  EXPECT_EQ(quantize_angle(0.5 * 2.0 * kPi / 8.0, 8.0), 2.0 * kPi / 8.0); // half a count: away from 0
}

TEST(Sensing, EncoderBitsAreThatManyPowersOfTwoOfCounts) {
  // encoder_bits = 12 is encoder_counts = 4096 bit for bit (the study reads either, issue #29).
  const std::string base =
      std::string("[implementation]\ncontrol_rate = 1000.0\nvelocity = \"difference\"\n");
  const StudyConfig counts = parse_study(base + "encoder_counts = 4096\n", "counts.toml");
  const StudyConfig bits = parse_study(base + "encoder_bits = 12\n", "bits.toml");
  EXPECT_EQ(bits.implementation.encoder_resolution(), counts.implementation.encoder_resolution());
  EXPECT_EQ(bits.implementation.encoder_resolution(), Vec5::Constant(4096.0));
  expect_same_series(simulate(counts), simulate(bits));
}

TEST(Sensing, FineEncodersConvergeToTheExactLoop) {
  // Quantization of the angles alone (velocity measured exactly): the motion's and torque's
  // deviation from the exact loop falls with the resolution, and vanishes for a huge one.
  const StudyConfig exact = paper_at(5000.0);
  const SimulationResult r0 = simulate(exact);
  ASSERT_EQ(r0.status, SimStatus::kOk) << r0.message;
  std::vector<double> dp, dT;
  // (2^12 .. 2^17 counts: the loop chatters, 2^12 and 2^14 lose contact: results/implementation.)
  for (double counts : {std::ldexp(1.0, 20), std::ldexp(1.0, 24), std::ldexp(1.0, 30), std::ldexp(1.0, 40)}) {
    StudyConfig st = exact;
    st.implementation.encoder_counts = Vec5::Constant(counts);
    const SimulationResult r = simulate(st);
    ASSERT_EQ(r.status, SimStatus::kOk) << r.message;
    dp.push_back(max_abs_difference(r.p, r0.p));
    dT.push_back(max_abs_difference(r.T, r0.T));
  }
  for (size_t k = 1; k < dp.size(); ++k) {
    EXPECT_LT(dp[k], dp[k - 1]) << ::testing::PrintToString(dp);
    EXPECT_LT(dT[k], dT[k - 1]) << ::testing::PrintToString(dT);
  }
  std::cout << "max |p - p_exact| " << ::testing::PrintToString(dp) << ", max |T - T_exact| "
            << ::testing::PrintToString(dT) << "\n";
  EXPECT_LT(dp.back(), 1e-9) << ::testing::PrintToString(dp);
  EXPECT_LT(dT.back(), 1e-4) << ::testing::PrintToString(dT);
}

// ---------------------------------------------------------------------------------------
// The differenced velocity.

/// Largest |theta_dot_m - theta_dot| over t_j in (0, 0.1] of theta_i(t) = a_i sin(w_i t + b_i).
double difference_error(double h, double filter = 0.0) {
  ImplementationConfig c;
  c.control_rate = 1.0 / h;
  c.velocity = SensedVelocity::kDifference;
  c.velocity_filter = filter;
  Sensor sensor(c, {});
  const Vec5 a(0.3, 0.2, 0.1, 0.5, 0.4), w(10, 20, 5, 15, 30), b(0.1, 0.2, 0.3, 0.4, 0.5);
  double worst = 0.0;
  const long n = std::lround(0.1 / h);
  for (long j = 0; j <= n; ++j) {
    const double t = static_cast<double>(j) * h;
    Vec5 theta, theta_dot;
    for (int i = 0; i < 5; ++i) {
      theta[i] = a[i] * std::sin(w[i] * t + b[i]);
      theta_dot[i] = a[i] * w[i] * std::cos(w[i] * t + b[i]);
    }
    const Measurement m = sensor.measure(j, theta, theta_dot);
    if (j == 0) {
      EXPECT_EQ(m.theta_dot, theta_dot) << "at t_0 the true velocity";
    }
    worst = std::max(worst, (m.theta_dot - theta_dot).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(Sensing, DifferencedVelocityHasFirstOrderErrorInThePeriod) {
  // Backward difference: error h/2 theta_ddot + O(h^2); the order from h to h/2 is 1.
  const double h = 1e-3;
  std::vector<double> err;
  for (int k = 0; k < 4; ++k)
    err.push_back(difference_error(h / std::pow(2.0, k)));
  for (size_t k = 1; k < err.size(); ++k) {
    const double order = std::log2(err[k - 1] / err[k]);
    EXPECT_NEAR(order, 1.0, 0.05) << ::testing::PrintToString(err);
  }
  // Its leading term: max |h/2 theta_ddot| = h/2 max a w^2 = 0.5e-3 * 0.4 * 900 = 0.18.
  EXPECT_NEAR(err[0] / 0.18, 1.0, 0.05);
}

TEST(Sensing, VelocityFilterIsTheExactDiscretization) {
  // A ramp theta = c t + theta_0 seen from rest (true velocity 0 at t_0): the differences are
  // c from instant 1 on, and the filter's output is c (1 - e^{-j h / T}) exactly.
  ImplementationConfig cfg;
  cfg.control_rate = 1000.0;
  cfg.velocity = SensedVelocity::kDifference;
  cfg.velocity_filter = 4e-3;
  Sensor sensor(cfg, {});
  const Vec5 c(1.0, -2.0, 0.5, 3.0, 0.25), theta0(0.1, 0.2, 0.3, 0.4, 0.5);
  const double h = 1e-3, T = 4e-3;
  for (int j = 0; j <= 30; ++j) {
    const Vec5 theta = theta0 + c * (j * h);
    const Measurement m = sensor.measure(j, theta, j == 0 ? Vec5::Zero().eval() : c);
    const double expected = -std::expm1(-j * h / T);
    for (int i = 0; i < 5; ++i)
      EXPECT_NEAR(m.theta_dot[i], c[i] * expected, 1e-11 * std::abs(c[i])) << "j = " << j << ", i = " << i;
  }
  // On the smooth motion the filter adds a lag: its error exceeds the unfiltered one.
  EXPECT_GT(difference_error(1e-4, 2e-3), difference_error(1e-4));
}

// ---------------------------------------------------------------------------------------
// Campaigns.

std::string sensing_campaign_text() {
  std::string t = paper_text();
  t = with_key(t, "campaign", "block", "4");
  t = with_key(t, "integrator", "abs_tol", "1e-8");
  t = with_key(t, "integrator", "rel_tol", "1e-8");
  t = with_key(t, "implementation", "control_rate", "5000");
  t = with_key(t, "implementation", "noise_theta", "[1e-6, 1e-6, 2e-6, 1e-6, 1e-6]");
  t = with_key(t, "implementation", "noise_theta_dot", "1e-3");
  t = with_key(t, "implementation", "encoder_counts", "1048576");
  return t;
}

TEST_F(CampaignTest, SensingCampaignIsBitIdenticalOnThreadsAndShards) {
  const std::string study = study_file("paper_sensing", sensing_campaign_text());
  const Args base{"campaign", study, "--samples", "8", "--quiet"};
  auto with = [&](Args extra) {
    Args a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const std::string one = path("threads1.h5"), two = path("threads2.h5");
  const Outcome r1 = run(with({"--threads", "1", "--out", one}));
  ASSERT_EQ(r1.exit_code, 0) << r1.all();
  const Outcome r2 = run(with({"--threads", "2", "--out", two}));
  ASSERT_EQ(r2.exit_code, 0) << r2.all();
  expect_same_campaign(one, two);

  const std::string s0 = path("shard0.h5"), s1 = path("shard1.h5"), merged = path("merged.h5");
  const Outcome o0 = run(with({"--threads", "1", "--shard", "0/2", "--out", s0}));
  const Outcome o1 = run(with({"--threads", "2", "--shard", "1/2", "--out", s1}));
  ASSERT_EQ(o0.exit_code, 0) << o0.all();
  ASSERT_EQ(o1.exit_code, 0) << o1.all();
  const Outcome m = run({"merge", merged, s0, s1});
  ASSERT_EQ(m.exit_code, 0) << m.all();
  expect_same_campaign(one, merged);

  // Each row is sample i with the noise of (seed, i): evaluated here, in this process.
  const StudyConfig st = parse_study(sensing_campaign_text(), "paper_sensing");
  const Sampler sampler(st.campaign.design, st.uncertainty, 8, st.campaign.seed);
  const auto datasets = read_datasets(one);
  const RawDataset& tv = datasets.at("metrics/max_abs_e");
  std::vector<double> first_column;
  for (std::uint64_t i : {0ULL, 5ULL}) {
    std::string message;
    const SampleMetrics direct = evaluate_sample(st, st.uncertainty, sampler.sample(static_cast<long>(i)),
                                                 message, nullptr, SensingStream{st.campaign.seed, i});
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(double_at(tv, 3 * i + static_cast<size_t>(c)), direct.at(Metric::kMaxAbsE, c))
          << "sample " << i;
    // Another sample's noise gives another row: the index is part of the key.
    const SampleMetrics other = evaluate_sample(st, st.uncertainty, sampler.sample(static_cast<long>(i)),
                                                message, nullptr, SensingStream{st.campaign.seed, i + 1});
    EXPECT_NE(other.at(Metric::kMaxAbsE, 2), direct.at(Metric::kMaxAbsE, 2));
  }
}

// ---------------------------------------------------------------------------------------
// Refusals, with the key named.

std::string refused_key(const std::string& implementation) {
  const std::string text = "[reference]\nduration = 0.1\n[implementation]\n" + implementation + "\n";
  try {
    parse_study(text, "bad.toml");
  } catch (const StudyError& e) {
    return e.key();
  }
  return "";
}

TEST(Sensing, BadInputRefusedWithTheKeyNamed) {
  const std::string rate = "control_rate = 5000\n";
  EXPECT_EQ(refused_key(rate + "noise_theta = [0, 0, -1e-3, 0, 0]"), "implementation.noise_theta");
  EXPECT_EQ(refused_key(rate + "noise_theta_dot = -0.1"), "implementation.noise_theta_dot");
  EXPECT_EQ(refused_key(rate + "encoder_counts = -4096"), "implementation.encoder_counts");
  EXPECT_EQ(refused_key(rate + "velocity = \"difference\"\nvelocity_filter = -1e-3"),
            "implementation.velocity_filter");
  EXPECT_EQ(refused_key(rate + "velocity = \"estimated\""), "implementation.velocity");
  // Sensing without sampled-data control.
  EXPECT_EQ(refused_key("encoder_counts = 4096"), "implementation.encoder_counts");
  EXPECT_EQ(refused_key("noise_theta = 1e-4"), "implementation.noise_theta");
  EXPECT_EQ(refused_key("noise_theta_dot = 1e-2"), "implementation.noise_theta_dot");
  EXPECT_EQ(refused_key("velocity = \"difference\""), "implementation.velocity");
  // Keys that do not apply to the velocity mode.
  EXPECT_EQ(refused_key(rate + "velocity = \"difference\"\nnoise_theta_dot = 1e-2"),
            "implementation.noise_theta_dot");
  EXPECT_EQ(refused_key(rate + "velocity_filter = 1e-3"), "implementation.velocity_filter");
  // Accepted.
  EXPECT_EQ(refused_key(rate + "encoder_counts = [4096, 4096, 16384, 4096, 4096]\nnoise_theta = 1e-4\n"
                               "velocity = \"difference\"\nvelocity_filter = 1e-3"),
            "");
  EXPECT_EQ(refused_key(rate + "noise_theta_dot = 1e-2"), "");
}

} // namespace
} // namespace bipedmc
