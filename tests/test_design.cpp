// design/gain_design.hpp and `bipedmc design`: the Lyapunov design (20)-(21) over an uncertainty box.

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "campaign/sample_metrics.hpp"
#include "cli_test_util.hpp"
#include "control/lyapunov_design.hpp"
#include "design/gain_design.hpp"
#include "design/sampled_data_bound.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"
#include "model/biped_model.hpp"
#include "sim/simulate.hpp"

namespace fs = std::filesystem;

namespace {

using namespace bipedmc;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string paper_text() {
  return read_text(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
}

/// A small, fast design section (64 samples, 11 reference times, 80 evaluations = 2 sweeps of the
/// 20 box coordinates per target).
const char* const kSmallDesign =
    "\n[design]\nsamples = 64\nreference_points = 11\nworst_case_evaluations = 80\n";

/// The paper study with a small design section and `extra` appended.
StudyConfig paper_study(const std::string& extra = "") {
  return parse_study(paper_text() + kSmallDesign + extra, "paper+design.toml");
}

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

template <int N>
void expect_bitwise(const Eigen::Matrix<double, N, 1>& a, const Eigen::Matrix<double, N, 1>& b,
                    const char* what) {
  for (int i = 0; i < N; ++i)
    EXPECT_EQ(bits(a[i]), bits(b[i])) << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

TEST(Design, AlphaMatchesEquation21ByHand) {
  // nu_target = 0.8, epsilon = (0.02, 0.04, 0.05), alpha_safety = 1.25:
  // alpha_i = 1.25 ln((1 + 0.8) / (1 - 0.8)) / (2 eps_i) = 1.25 ln 9 / (2 eps_i).
  StudyConfig study = paper_study("nu_target = 0.8\n");
  study.controller.epsilon = Vec3(0.02, 0.04, 0.05);
  study.controller.alpha_safety = 1.25;
  const GainDesignResult r = design_gains(study, study.design, 2);
  const double ln9 = 2.1972245773362196; // ln 9
  const Vec3 by_hand(1.25 * ln9 / 0.04, 1.25 * ln9 / 0.08, 1.25 * ln9 / 0.10);
  for (int i = 0; i < kNumCoords; ++i) {
    EXPECT_NEAR(r.nu[i], 0.8, 1e-14) << i;
    EXPECT_NEAR(r.alpha[i], by_hand[i], 1e-9 * by_hand[i]) << i;
    // And (21) with the nu the design reports, exactly as written in the paper.
    const double exact =
        1.25 / (2.0 * study.controller.epsilon[i]) * std::log((1.0 + r.nu[i]) / (1.0 - r.nu[i]));
    EXPECT_NEAR(r.alpha[i], exact, 1e-12 * exact) << i;
  }
  EXPECT_NEAR(by_hand[kHipX], 68.66326804175686, 1e-9);
  EXPECT_FALSE(r.controller.alpha_from_epsilon);
  expect_bitwise(r.controller.alpha, r.alpha, "controller.alpha");
}

class DesignAgainstSimulation : public ::testing::TestWithParam<TorqueDistribution> {};

TEST_P(DesignAgainstSimulation, StartOfTheDspMatchesTheLyapunovDiagnosticsOfSimulate) {
  // At t = 0 the simulated plant sits exactly on the reference with e = 0 and int e = 0, so s = 0:
  // the design's Delta_D and K there are the ones BipedRecorder (src/sim/biped_recorder.cpp) stores.
  StudyConfig study = paper_study();
  study.controller.distribution = GetParam();
  study.reference.duration = 0.01; // one short stretch is enough
  study.integrator.dt_output = 0.005;
  const SimulationResult sim = simulate(study);
  ASSERT_GE(sim.t.size(), 1);
  const BipedModel plant = make_model(study.robot);
  const BipedModel estimate = make_model(perturbed(study.robot, study.perturbation.errors));
  const ReferencePointEvaluation e =
      evaluate_reference_point(study.controller, plant, estimate, DspReference(study.reference).at(0.0));
  ASSERT_TRUE(e.reachable);
  for (int k = 0; k < kNumLinks; ++k)
    EXPECT_NEAR(e.delta_D[k], sim.delta_D(0, k), 1e-9 * (1.0 + std::abs(sim.delta_D(0, k)))) << k;
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_NEAR(e.K(i, i), sim.K_diag(0, i), 1e-10) << i;
  EXPECT_GT(e.delta_D.cwiseAbs().maxCoeff(), 1.0); // the paper's +40 % error is felt
}

INSTANTIATE_TEST_SUITE_P(Distributions, DesignAgainstSimulation,
                         ::testing::Values(TorqueDistribution::kPseudoInverse,
                                           TorqueDistribution::kFrictionOptimal,
                                           TorqueDistribution::kMinActuatorTorque),
                         [](const ::testing::TestParamInfo<TorqueDistribution>& info) {
                           return std::string(to_string(info.param));
                         });

TEST(Design, ZeroBoxGivesZeroUncertaintyAndUnitKMin) {
  // No uncertainty: the estimate is the plant, Delta_D = 0 and C C_hat^- = I (the known answer).
  StudyConfig study = paper_study("k_min_margin = 1.0\neta_margin = 1.0\n");
  study.uncertainty.bound = RelativeErrors{};
  const GainDesignResult r = design_gains(study, study.design, 2);
  for (int k = 0; k < kNumLinks; ++k)
    EXPECT_LE(r.worst[static_cast<size_t>(kTargetDeltaD + k)].searched, 1e-9) << k;
  EXPECT_NEAR(r.k_min, 1.0, 1e-12);
  EXPECT_LE(r.eta.maxCoeff(), 1e-9);
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_LE(r.nu[i], 0.9 + 1e-12) << i;
  for (int q = 0; q < kNumDesignTargets; ++q)
    EXPECT_EQ(r.worst[static_cast<size_t>(q)].evaluations, 0) << "nothing to search in a zero box";
}

TEST(Design, SigmaMakesTheLargestNuExactlyTheTarget) {
  const StudyConfig study = paper_study();
  const GainDesignResult r = design_gains(study, study.design, 2);
  ASSERT_FALSE(r.sigma_kept);
  // Re-evaluate nu of (20) with the written gains, independently of the design code: over every box
  // sample and every searched worst point, as max_nu_along_reference does for `simulate`.
  const DspReference reference(study.reference);
  const Sampler sampler = design_sampler(study, study.design);
  const auto nu_at = [&](const std::array<double, kNumSampled>& v) {
    const BipedModel estimate = make_model(perturbed(study.robot, relative_errors_of(v)));
    return max_nu_along_reference(estimate, r.controller, reference, study.design.reference_points);
  };
  Vec3 nu_max = Vec3::Zero();
  for (long i = 0; i < study.design.samples; ++i) {
    const Vec3 nu = nu_at(sampler.sample(i));
    EXPECT_LE(nu.maxCoeff(), study.design.nu_target + 1e-12) << "sample " << i;
    nu_max = nu_max.cwiseMax(nu);
  }
  for (int q = kTargetCEta; q < kNumDesignTargets; ++q)
    nu_max = nu_max.cwiseMax(nu_at(r.worst[static_cast<size_t>(q)].at));
  for (int i = 0; i < kNumCoords; ++i) {
    EXPECT_NEAR(nu_max[i], study.design.nu_target, 1e-12) << kCoordNames[static_cast<size_t>(i)];
    EXPECT_NEAR(r.nu[i], study.design.nu_target, 1e-14);
    EXPECT_GT(r.sigma[i], 0.0);
  }
}

TEST(Design, DesignedGainsWrittenBackReadTheSame) {
  const StudyConfig study = paper_study();
  const GainDesignResult r = design_gains(study, study.design, 2);
  StudyConfig designed = study;
  designed.controller = r.controller;
  const StudyConfig back = parse_study(format_study_toml(designed, "test"), "designed.toml");
  expect_bitwise(back.controller.eta, r.eta, "eta");
  expect_bitwise(back.controller.sigma, r.sigma, "sigma");
  expect_bitwise(back.controller.alpha, r.alpha, "alpha");
  EXPECT_EQ(bits(back.controller.k_min), bits(r.k_min));
  EXPECT_FALSE(back.controller.alpha_from_epsilon);
  // The box and the [design] section come back too: designing again gives the same numbers.
  const GainDesignResult again = design_gains(back, back.design, 1);
  expect_bitwise(again.eta, r.eta, "eta (again)");
  expect_bitwise(again.alpha, r.alpha, "alpha (again)");
  // The simulation of the written study uses exactly these gains (alpha not recomputed by (21)).
  EXPECT_EQ(bits(back.controller.alpha[kTrunk]), bits(r.alpha[kTrunk]));
}

TEST(Design, EtaCoversEverySampleAndTheSearchOnlyWorsens) {
  const StudyConfig study = paper_study();
  const GainDesignResult r = design_gains(study, study.design, 2);
  const DspReference reference(study.reference);
  const Sampler sampler = design_sampler(study, study.design);
  Vec5 worst_delta = Vec5::Zero();
  double worst_K = 1e300;
  for (long i = 0; i < study.design.samples; ++i) {
    const BoxPointEvaluation e = evaluate_box_point(study, reference, relative_errors_of(sampler.sample(i)),
                                                    r.eta, study.design.reference_points);
    ASSERT_TRUE(e.reachable) << e.failure;
    for (int k = 0; k < kNumLinks; ++k)
      EXPECT_LE(e.max_abs_delta_D[k] * study.design.eta_margin, r.eta[k] * (1 + 1e-15)) << "sample " << i;
    EXPECT_GE(e.min_K_diag * study.design.k_min_margin, r.k_min);
    worst_delta = worst_delta.cwiseMax(e.max_abs_delta_D);
    worst_K = std::min(worst_K, e.min_K_diag);
  }
  for (int k = 0; k < kNumLinks; ++k) {
    const DesignWorstCase& w = r.worst[static_cast<size_t>(kTargetDeltaD + k)];
    EXPECT_EQ(w.sampled, worst_delta[k]) << k;
    EXPECT_GE(w.searched, w.sampled) << k;
    EXPECT_EQ(r.eta[k], study.design.eta_margin * w.searched);
    EXPECT_GT(w.evaluations, 0);
  }
  const DesignWorstCase& K = r.worst[kTargetKMin];
  EXPECT_EQ(K.sampled, worst_K);
  EXPECT_LE(K.searched, K.sampled);
  // The searched worst points are real box points with the reported values.
  for (int k = 0; k < kNumLinks; ++k) {
    const DesignWorstCase& w = r.worst[static_cast<size_t>(kTargetDeltaD + k)];
    const BoxPointEvaluation e =
        evaluate_box_point(study, reference, relative_errors_of(w.at), r.eta, study.design.reference_points);
    EXPECT_EQ(e.max_abs_delta_D[k], w.searched) << k;
  }
  // In this box the search does find worse points than the samples for some target.
  bool any = false;
  for (const auto& w : r.worst)
    any = any || w.improved_by_search;
  EXPECT_TRUE(any);
}

TEST(Design, KeepSigmaTooSmallIsRefusedNamingTheCoordinate) {
  StudyConfig study = paper_study("keep_sigma = true\n");
  study.controller.sigma = Vec3(1000.0, 1000.0, 0.0); // theta_3: nu = 1 / K_min > 1
  try {
    design_gains(study, study.design, 2);
    FAIL() << "not refused";
  } catch (const DesignRefused& e) {
    EXPECT_EQ(e.kind(), DesignRefused::Kind::kInfeasible);
    const std::string what = e.what();
    EXPECT_NE(what.find("theta_3"), std::string::npos) << what;
    EXPECT_NE(what.find("nu = "), std::string::npos) << what;
    EXPECT_NE(what.find("sigma"), std::string::npos) << what;
  }
  // Large enough sigma passes and is kept.
  study.controller.sigma = Vec3(1000.0, 1000.0, 1000.0);
  const GainDesignResult r = design_gains(study, study.design, 2);
  expect_bitwise(r.sigma, study.controller.sigma, "sigma");
  EXPECT_TRUE(r.sigma_kept);
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_LT(r.nu[i], 0.2);
}

TEST(DesignSampledData, StabilityLimitIsWhereARootCrossesTheUnitCircle) {
  // s_{j+1} = s_j - a s_{j-D}: companion matrix of z^{D+1} - z^D + a; spectral radius < 1 just
  // below the limit, > 1 just above it.
  EXPECT_DOUBLE_EQ(zoh_stability_limit(0.0), 2.0);
  EXPECT_NEAR(zoh_stability_limit(1.0), 1.0, 1e-15);
  EXPECT_NEAR(zoh_stability_limit(2.0), (std::sqrt(5.0) - 1.0) / 2.0, 1e-15);
  EXPECT_EQ(zoh_stability_limit(0.5), zoh_stability_limit(1.0)); // a fraction counts as a period
  for (int D = 0; D <= 5; ++D) {
    const double lim = zoh_stability_limit(D);
    for (double f : {0.999, 1.001}) {
      const int n = D + 1;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n); // state (s_j, s_{j-1}, ..., s_{j-D})
      A(0, 0) += 1.0;
      A(0, D) -= f * lim;
      for (int k = 1; k < n; ++k)
        A(k, k - 1) = 1.0;
      const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
      if (f < 1.0)
        EXPECT_LT(rho, 1.0) << "D = " << D;
      else
        EXPECT_GT(rho, 1.0) << "D = " << D;
    }
  }
}

TEST(DesignSampledData, RateBoundRefusalAndTheWiderBoundaryLayerItSuggests) {
  StudyConfig study = paper_study();
  const GainDesignResult r = design_gains(study, study.design, 2);
  const SampledDataBound b = sampled_data_bound(r, r.controller, study.implementation);
  EXPECT_FALSE(b.sampled);
  EXPECT_TRUE(b.holds);
  for (int i = 0; i < kNumCoords; ++i) {
    const double K = std::max(r.worst_abs_K(i, i), r.k_min);
    EXPECT_DOUBLE_EQ(b.lambda[i], K * r.alpha[i] * (r.C_eta[i] + r.sigma[i]));
    EXPECT_DOUBLE_EQ(b.min_rate[i], b.lambda[i] / 2.0);
  }
  const double f_min = b.min_control_rate;
  EXPECT_GT(f_min, 100.0);

  // Above the bound: the same design, bit for bit (the rate does not enter the design).
  study.implementation.control_rate = 2.0 * f_min;
  const GainDesignResult fast = design_gains(study, study.design, 2);
  expect_bitwise(fast.alpha, r.alpha, "alpha");
  expect_bitwise(fast.sigma, r.sigma, "sigma");

  // Below it: refused, naming the rate and the boundary layer that would do.
  study.implementation.control_rate = 0.5 * f_min;
  Vec3 eps_needed = Vec3::Zero();
  try {
    design_gains(study, study.design, 2);
    FAIL() << "a design the sampled controller cannot follow was not refused";
  } catch (const DesignRefused& e) {
    EXPECT_EQ(e.kind(), DesignRefused::Kind::kSampledData);
    const std::string what = e.what();
    EXPECT_NE(what.find("implementation.control_rate"), std::string::npos) << what;
    EXPECT_NE(what.find("controller.epsilon"), std::string::npos) << what;
    eps_needed = sampled_data_bound(r, r.controller, study.implementation).epsilon_needed;
  }
  // alpha of (21) scales as 1/epsilon and sigma does not depend on it: the suggested epsilon
  // (a hair wider) is accepted at that rate.
  study.controller.epsilon = 1.0001 * eps_needed;
  const GainDesignResult wide = design_gains(study, study.design, 2);
  expect_bitwise(wide.sigma, r.sigma, "sigma");
  EXPECT_LE(sampled_data_bound(wide, wide.controller, study.implementation).min_control_rate,
            study.implementation.control_rate);
}

TEST(DesignSensing, TheVelocityErrorBoundsAreTheClosedForms) {
  // Differenced encoders: q f_c of quantization, 3 sqrt(2) sd f_c of noise, (h/2 + T) max|theta_ddot|
  // of lag, the filter's white-noise gain sqrt(a / (2 - a)); a velocity sensor: 3 sd.
  StudyConfig study = paper_study();
  study.implementation.control_rate = 2000.0;
  study.implementation.encoder_counts = Vec5::Constant(65536.0);
  study.implementation.noise_theta = Vec5::Constant(1e-5);
  study.implementation.velocity = SensedVelocity::kDifference;
  const SensingErrorBound b = sensing_error_bound(study, 11);
  ASSERT_TRUE(b.sensing);
  const double q = 2.0 * M_PI / 65536.0;
  for (int i = 0; i < kNumLinks; ++i) {
    EXPECT_DOUBLE_EQ(b.theta[i], 0.5 * q + 3e-5);
    EXPECT_DOUBLE_EQ(b.theta_dot_quantization[i], q * 2000.0);
    EXPECT_DOUBLE_EQ(b.theta_dot_noise[i], 3.0 * std::sqrt(2.0) * 1e-5 * 2000.0);
    EXPECT_DOUBLE_EQ(b.theta_dot_lag[i], 0.5 / 2000.0 * b.max_theta_ddot[i]);
    EXPECT_GT(b.max_theta_ddot[i], 0.0);
  }
  // s = |R| theta_dot + 2 Lambda |R| theta, and what it adds to (20).
  const Vec3 p_dot = b.R_max * b.theta_dot, p = b.R_max * b.theta;
  const Vec3& L = study.controller.Lambda;
  for (int i = 0; i < kNumCoords; ++i) {
    EXPECT_DOUBLE_EQ(b.s[i], p_dot[i] + 2.0 * L[i] * p[i]);
    EXPECT_DOUBLE_EQ(b.disturbance[i], 2.0 * L[i] * p_dot[i] + L[i] * L[i] * p[i] + (b.B_max * p_dot)[i]);
  }
  // A filter with a = 1/2 (T = h / ln 2): gain sqrt(1/3), lag h/2 + T.
  study.implementation.velocity_filter = 1.0 / (2000.0 * std::log(2.0));
  const SensingErrorBound f = sensing_error_bound(study, 11);
  EXPECT_NEAR(f.filter_gain, std::sqrt(1.0 / 3.0), 1e-15);
  EXPECT_NEAR(f.theta_dot_quantization[0], std::sqrt(1.0 / 3.0) * q * 2000.0, 1e-12);
  EXPECT_DOUBLE_EQ(f.theta_dot_lag[0],
                   (0.5 / 2000.0 + study.implementation.velocity_filter) * f.max_theta_ddot[0]);
  // A velocity sensor: 3 sd, no lag.
  study.implementation.velocity = SensedVelocity::kMeasured;
  study.implementation.velocity_filter = 0.0;
  study.implementation.noise_theta_dot = Vec5::Constant(0.01);
  const SensingErrorBound m = sensing_error_bound(study, 11);
  EXPECT_DOUBLE_EQ(m.theta_dot[2], 0.03);
  // The ideal controller sees the true state: nothing.
  EXPECT_FALSE(sensing_error_bound(paper_study(), 11).sensing);
}

TEST(DesignSensing, SigmaCoversTheSensingDisturbanceAndABlindControllerIsRefusedWithARemedy) {
  StudyConfig study = paper_study();
  const GainDesignResult ideal = design_gains(study, study.design, 2);
  // 2^20 counts at 5 kHz, differenced: s error well inside the paper's epsilon; sigma grows so
  // that nu of (20) with the sensing disturbance is the target again.
  study.implementation.control_rate = 5000.0;
  study.implementation.encoder_bits = Vec5::Constant(20.0);
  study.implementation.velocity = SensedVelocity::kDifference;
  const GainDesignResult r = design_gains(study, study.design, 2);
  ASSERT_TRUE(r.sensing.sensing);
  for (int i = 0; i < kNumCoords; ++i) {
    EXPECT_GT(r.sensing.disturbance[i], 0.0);
    EXPECT_LT(r.sensing.s[i], study.controller.epsilon[i]);
    EXPECT_GT(r.sigma[i], ideal.sigma[i]) << i;
    const double nu = (r.C_eta[i] + r.sensing.disturbance[i]) / (r.k_min * (r.C_eta[i] + r.sigma[i]));
    EXPECT_NEAR(nu, study.design.nu_target, 1e-12) << i;
    EXPECT_NEAR(r.nu[i], nu, 1e-15) << i;
  }
  // 2^12 counts: the sensing error of s exceeds the boundary layer; refused, naming the
  // resolution that would do, and that resolution is accepted.
  study.implementation.encoder_bits = Vec5::Constant(12.0);
  int bits = 0;
  try {
    design_gains(study, study.design, 2);
    FAIL() << "a controller blind to its boundary layer was designed";
  } catch (const DesignRefused& e) {
    EXPECT_EQ(e.kind(), DesignRefused::Kind::kSensing);
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot resolve its own boundary layer"), std::string::npos) << what;
    const size_t at = what.find("encoder_bits = ");
    ASSERT_NE(at, std::string::npos) << what;
    bits = std::stoi(what.substr(at + 15));
  }
  EXPECT_GT(bits, 12);
  study.implementation.encoder_bits = Vec5::Constant(bits);
  EXPECT_TRUE(
      boundary_layer_problem(sensing_error_bound(study, study.design.reference_points), study).empty());
  study.implementation.encoder_bits = Vec5::Constant(bits - 1);
  EXPECT_FALSE(
      boundary_layer_problem(sensing_error_bound(study, study.design.reference_points), study).empty());
}

TEST(DesignSampledData, TheBoundSeparatesStableFromUnstableSampledRuns) {
  // The paper's case with the designed gains, simulated under zero-order hold at twice and at a
  // third of the design's bound: the boundary layer holds at the first rate and is lost (or
  // the sample fails) at the second.  The bound is an estimate; these factors leave room for it.
  StudyConfig study = paper_study();
  const GainDesignResult r = design_gains(study, study.design, 2);
  const double f_min = sampled_data_bound(r, r.controller, study.implementation).min_control_rate;
  study.controller = r.controller;
  const auto run_at = [&](double rate) {
    StudyConfig s = study;
    s.implementation.control_rate = rate;
    SampleMetrics m;
    const SimulationResult res = simulate(s);
    compute_metrics(res, m);
    return m;
  };
  const SampleMetrics ok = run_at(2.0 * f_min);
  ASSERT_EQ(ok.status, SimStatus::kOk);
  for (int i = 0; i < kNumCoords; ++i)
    EXPECT_EQ(ok.at(kSOutsideFraction, i), 0.0);
  const SampleMetrics bad = run_at(f_min / 3.0);
  bool lost = bad.status != SimStatus::kOk;
  for (int i = 0; i < kNumCoords; ++i)
    lost = lost || bad.at(kSOutsideFraction, i) > 0.0;
  EXPECT_TRUE(lost) << "at a third of the bound the boundary layer still holds";
}

TEST(Design, UnreachableBoxIsRefusedWithThePointAndTime) {
  // Legs up to 30 % shorter in the estimate cannot reach the hip height of the reference.
  StudyConfig study = paper_study();
  study.uncertainty.side = BoundSide::kSymmetric;
  study.uncertainty.bound.l = Vec5::Constant(0.3);
  try {
    design_gains(study, study.design, 2);
    FAIL() << "not refused";
  } catch (const DesignRefused& e) {
    EXPECT_EQ(e.kind(), DesignRefused::Kind::kUnreachable);
    const std::string what = e.what();
    EXPECT_NE(what.find("box sample"), std::string::npos) << what;
    EXPECT_NE(what.find("l = ["), std::string::npos) << what;
    EXPECT_NE(what.find("t = "), std::string::npos) << what;
    EXPECT_NE(what.find("unreachable"), std::string::npos) << what;
  }
}

TEST(Design, ResultDoesNotDependOnTheThreadCount) {
  const StudyConfig study = paper_study();
  const GainDesignResult a = design_gains(study, study.design, 1);
  const GainDesignResult b = design_gains(study, study.design, 2);
  expect_bitwise(a.eta, b.eta, "eta");
  expect_bitwise(a.sigma, b.sigma, "sigma");
  expect_bitwise(a.nu, b.nu, "nu");
  expect_bitwise(a.alpha, b.alpha, "alpha");
  EXPECT_EQ(bits(a.k_min), bits(b.k_min));
  EXPECT_EQ(a.evaluations, b.evaluations);
  for (int q = 0; q < kNumDesignTargets; ++q) {
    EXPECT_EQ(bits(a.worst[static_cast<size_t>(q)].searched), bits(b.worst[static_cast<size_t>(q)].searched));
    EXPECT_EQ(a.worst[static_cast<size_t>(q)].sample, b.worst[static_cast<size_t>(q)].sample);
    EXPECT_EQ(a.worst[static_cast<size_t>(q)].at, b.worst[static_cast<size_t>(q)].at);
  }
  EXPECT_EQ(a.threads, 1);
  EXPECT_EQ(b.threads, 2);
}

TEST(DesignStudyFile, DefaultsAndEveryKey) {
  const StudyConfig d = parse_study("", "empty.toml");
  EXPECT_EQ(d.design.samples, 1024);
  EXPECT_EQ(d.design.reference_points, 51);
  EXPECT_FALSE(d.design.keep_sigma);
  const StudyConfig s =
      parse_study("[design]\nsamples = 10\nreference_points = 2\nworst_case_evaluations = 0\n"
                  "eta_margin = 1\nk_min_margin = 0.5\nnu_target = 0.75\nkeep_sigma = true\n",
                  "design.toml");
  EXPECT_EQ(s.design.samples, 10);
  EXPECT_EQ(s.design.reference_points, 2);
  EXPECT_EQ(s.design.worst_case_evaluations, 0);
  EXPECT_EQ(s.design.eta_margin, 1.0);
  EXPECT_EQ(s.design.k_min_margin, 0.5);
  EXPECT_EQ(s.design.nu_target, 0.75);
  EXPECT_TRUE(s.design.keep_sigma);
}

TEST(DesignStudyFile, OutOfRangeValuesNameTheKey) {
  const std::pair<const char*, const char*> bad[] = {
      {"samples = 0", "design.samples"},
      {"reference_points = 1", "design.reference_points"},
      {"eta_margin = 0.9", "design.eta_margin"},
      {"k_min_margin = 0", "design.k_min_margin"},
      {"k_min_margin = 1.5", "design.k_min_margin"},
      {"nu_target = 1", "design.nu_target"},
      {"keep_sigma = 1", "design.keep_sigma"},
      {"worst_case_evaluations = -1", "design.worst_case_evaluations"},
      {"nu = 0.5", "design.nu"}};
  for (const auto& [line, key] : bad) {
    try {
      parse_study(std::string("[design]\n") + line + "\n", "bad.toml");
      ADD_FAILURE() << line << " accepted";
    } catch (const StudyError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
}

// --- The command line ------------------------------------------------------------------------

using test::CliRun;
using test::run;

class DesignCli : public test::TempDirTest {
protected:
  DesignCli() : TempDirTest("bipedmc_design") {}
};

TEST_F(DesignCli, WritesTheStudyAndTheJsonAndPrintsTheTable) {
  const std::string study = write("paper_small.toml", paper_text() + kSmallDesign);
  const std::string out = (dir_ / "designed.toml").string(), json = (dir_ / "designed.json").string();
  const CliRun r = run("design " + study + " --output " + out + " --json " + json + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* text : {"eta [N m]", "K_min [-]", "sigma", "nu of (20)", "alpha", "sampled", "searched",
                           "does NOT cover the box"})
    EXPECT_NE(r.output.find(text), std::string::npos) << text << "\n" << r.output;
  const std::string written = read_text(out);
  EXPECT_EQ(written.rfind("# Generated by bipedmc", 0), 0u) << written;
  EXPECT_NE(written.find("Command: bipedmc design " + study + " --output " + out), std::string::npos);
  const StudyConfig back = parse_study(written, out);
  const StudyConfig reloaded = load_study(study);
  const GainDesignResult r2 = design_gains(reloaded, reloaded.design, 2);
  expect_bitwise(back.controller.eta, r2.eta, "eta");
  expect_bitwise(back.controller.alpha, r2.alpha, "alpha");
  EXPECT_FALSE(back.controller.alpha_from_epsilon);
  EXPECT_NE(read_text(json).find("\"worst_cases\""), std::string::npos);
  EXPECT_TRUE(test::temporaries_beside(out).empty());
  // A coupling above 1 - nu voids the scalar argument of (20): said on stdout and in the JSON
  // for exactly those rows (issue #29).
  const nlohmann::json j = nlohmann::json::parse(read_text(json));
  std::string voided;
  for (int i = 0; i < 3; ++i)
    if (j["design"]["nu"][i].get<double>() + j["coupling"][i].get<double>() >= 1.0)
      voided += voided.empty() ? kCoordNames[static_cast<size_t>(i)]
                               : std::string(", ") + kCoordNames[static_cast<size_t>(i)];
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(j["coupling_voids_20"][i].get<bool>(),
              j["design"]["nu"][i].get<double>() + j["coupling"][i].get<double>() >= 1.0);
  EXPECT_EQ(r.output.find("warning         nu + coupling >= 1 for ") != std::string::npos, !voided.empty())
      << r.output;
}

TEST_F(DesignCli, BadStudyExitsTwoNamingTheKey) {
  const std::string study = write("bad.toml", "[design]\nnu_target = 1.5\n");
  const std::string out = (dir_ / "o.toml").string();
  const CliRun r = run("design " + study + " --output " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("design.nu_target"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run("design " + (dir_ / "missing.toml").string()).status, 2);
  EXPECT_EQ(run("design").status, 2);
}

TEST_F(DesignCli, RefusalExitsTwoWithTheReasonAndWritesNothing) {
  // keep_sigma with sigma = 0: nu_i = 1 / K_min > 1 for every coordinate, x_h is named first.
  std::string text = paper_text() + kSmallDesign + "keep_sigma = true\n";
  const std::string paper_sigma = "sigma = [5, 5, 20]";
  ASSERT_NE(text.find(paper_sigma), std::string::npos);
  text.replace(text.find(paper_sigma), paper_sigma.size(), "sigma = [0, 0, 0]");
  const std::string zero = write("zero.toml", text);
  const std::string out = (dir_ / "o.toml").string();
  const CliRun r = run("design " + zero + " --output " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("design refused"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("x_h"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(DesignCli, AnOutputInAMissingDirectoryIsRefusedBeforeAnyWork) {
  const std::string study = write("paper_small.toml", paper_text() + kSmallDesign);
  const CliRun r = run("design " + study + " --output " + (dir_ / "no" / "such" / "dir.toml").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
}

} // namespace
