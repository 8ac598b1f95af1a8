// Independent checks of src/model/actuation: the map between generalized torques T (conjugate
// to the absolute angles theta) and actuator torques tau (conjugate to the joint angles q).
#include <cmath>

#include <gtest/gtest.h>

#include "model/actuation.hpp"
#include "model_reference.hpp"

namespace bipedmc {
namespace {

using ref::VectorXd;

constexpr int kSamples = 200;

/// Joint angles by their definition (distal minus proximal link, feet fixed at angle 0):
/// q = (-th1, th1 - th2, th2 - th3, th4 - th3, th5 - th4, -th5).  `front_ankle_sign` = -1 gives
/// a deliberately wrong q_fa = +th5.
Vec6 joint_angles(const Vec5& th, double front_ankle_sign = 1.0) {
  Vec6 q;
  q << -th[0], th[0] - th[1], th[1] - th[2], th[3] - th[2], th[4] - th[3], -front_ankle_sign * th[4];
  return q;
}

/// q_dot = (dq/dtheta) theta_dot by a central difference of the definition (q is linear in
/// theta, so the only error is round-off ~ eps |theta| / h ~ 1e-10 at h = 1e-6).
Vec6 joint_rates(const Vec5& th, const Vec5& thd, double front_ankle_sign = 1.0) {
  return ref::fd_directional([&](const VectorXd& t) { return joint_angles(t, front_ankle_sign); }, th, thd,
                             1e-6);
}

class ActuationTest : public ref::VariantTest {};

TEST_P(ActuationTest, RoundTripAndPassiveRearAnkle) {
  for (int k = 0; k < kSamples; ++k) {
    const Vec5 T = rng.uniform5(-50.0, 50.0);
    const Vec6 tau = actuator_from_generalized(T);
    EXPECT_EQ(tau[kRearAnkle], 0.0); // exactly: the rear ankle is passive in the DSP
    // Sums of at most five terms of |T| <= 50 N m: a few ulps of 250 ~ 1e-13.
    EXPECT_LE(ref::max_abs_diff(generalized_from_actuator(tau), T), 1e-12) << T.transpose();
    // And the other way round on the subspace tau_ra = 0.
    Vec6 tau_in;
    tau_in << 0.0, rng.uniform5(-50.0, 50.0);
    EXPECT_LE(ref::max_abs_diff(actuator_from_generalized(generalized_from_actuator(tau_in)), tau_in), 1e-12);
  }
}

TEST_P(ActuationTest, MapIsTransposedJointJacobian) {
  // T = A^T tau with A = dq/dtheta: generalized_from_actuator(e_k) is row k of A.
  const auto q = [](const VectorXd& t) { return joint_angles(t); };
  const ref::MatrixXd A = ref::fd_jacobian(q, Vec5::Zero(), 1e-3); // linear: exact up to round-off
  for (int k = 0; k < kNumActuators; ++k) {
    EXPECT_LE(ref::max_abs_diff(generalized_from_actuator(Vec6::Unit(k)), A.row(k).transpose()), 1e-12)
        << kActuatorNames[static_cast<size_t>(k)];
  }
}

TEST_P(ActuationTest, PowerBalanceAtDspStates) {
  int checks = 0, wrong_detected = 0;
  for (int k = 0; k < kSamples / 4; ++k) {
    // DSP velocities (both feet fixed) as well as arbitrary ones: the identity is kinematic.
    const ref::DspState s = ref::random_dsp_state(params, rng);
    for (const Vec5& thd : {s.theta_dot, rng.uniform5(-3.0, 3.0)}) {
      const Vec6 q_dot = joint_rates(s.theta, thd);
      // The model's q_dot = A theta_dot (joint friction uses it) is the difference of q.
      EXPECT_LE(ref::max_abs_diff(bipedmc::joint_rates(thd), q_dot), 1e-8) << thd.transpose();
      // Any tau, including a torque at the rear ankle.
      Vec6 tau;
      tau << rng.uniform(-50.0, 50.0), rng.uniform5(-50.0, 50.0);
      const Vec5 T = generalized_from_actuator(tau);
      // |tau| |q_dot| ~ 1e3 W; q_dot carries ~1e-10 relative error.
      EXPECT_NEAR(tau.dot(q_dot), T.dot(thd), 1e-6);
      const Vec5 T2 = rng.uniform5(-50.0, 50.0);
      EXPECT_NEAR(actuator_from_generalized(T2).dot(q_dot), T2.dot(thd), 1e-6);
      // The test can fail: with q_fa = +th5 the balance is off by exactly 2 tau_fa th5_dot.
      const double wrong_error = tau.dot(joint_rates(s.theta, thd, -1.0)) - T.dot(thd);
      EXPECT_NEAR(wrong_error, 2.0 * tau[kFrontAnkle] * thd[kFrontShank], 1e-6);
      ++checks;
      if (std::abs(wrong_error) > 1e-6) ++wrong_detected;
    }
  }
  EXPECT_EQ(wrong_detected, checks) << "the wrong joint-angle definition passed the power balance";
}

INSTANTIATE_TEST_SUITE_P(ParamVariants, ActuationTest, ::testing::Range(0, ref::kNumVariants),
                         ref::variant_name);

} // namespace
} // namespace bipedmc
