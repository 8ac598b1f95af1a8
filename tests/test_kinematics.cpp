// Independent checks of src/model/kinematics: Jacobians and their rates against finite
// differences, the closed-form inverse kinematics (round trip, failure reporting, knee branch)
// and the determinant of [R; J].
#include <cmath>

#include <gtest/gtest.h>

#include "model/kinematics.hpp"
#include "model_reference.hpp"

namespace bipedmc {
namespace {

using ref::VectorXd;

constexpr int kStates = 40;
// Central differences of functions built from l sin, l cos (l < 0.4 m, |r| < 1.5 m):
// truncation h^2/6 * 1.5 ~ 2.5e-13 and round-off eps * 1.5 / h ~ 2e-10 at h = 1e-6.
constexpr double kJacStep = 1e-6;
constexpr double kJacTol = 1e-8;
// For the rates the perturbation is h * theta_dot with |theta_dot| up to ~5 rad/s: the errors
// above grow by at most |theta_dot|^3 ~ 1e2 (truncation) and stay ~ 1e-10 (round-off).
constexpr double kRateTol = 1e-8;

class KinematicsTest : public ref::VariantTest {};

TEST_P(KinematicsTest, PositionsMatchReferenceChain) {
  for (const auto& s : mixed_states(kStates)) {
    const ref::ChainPoints c = ref::chain_points(params, s.theta);
    const auto joints = joint_positions(params, s.theta);
    // Exact up to a few rounding errors of sums of O(1) terms.
    EXPECT_LE(ref::max_abs_diff(link_com_positions(params, s.theta), c.com), 1e-14);
    EXPECT_LE(ref::max_abs_diff(com_position(params, s.theta), ref::body_com(params, s.theta)), 1e-14);
    EXPECT_LE(ref::max_abs_diff(hip_position(params, s.theta), c.distal.col(kRearThigh)), 1e-14);
    EXPECT_LE(ref::max_abs_diff(front_foot_position(params, s.theta), c.distal.col(kFrontShank)), 1e-14);
    for (int i = 0; i < kNumLinks; ++i) {
      EXPECT_LE(ref::max_abs_diff(joints.col(i), c.distal.col(i)), 1e-14) << "joint " << i;
    }
    const Vec3 p = task_coordinates(params, s.theta);
    EXPECT_LE(ref::max_abs_diff(p.head<2>(), c.distal.col(kRearThigh)), 1e-14);
    EXPECT_EQ(p[kTrunk], s.theta[kTorso]);
  }
}

TEST_P(KinematicsTest, JacobiansMatchFiniteDifferences) {
  const auto task = [&](const VectorXd& th) { return task_coordinates(params, th); };
  const auto residual = [&](const VectorXd& th) { return constraint_residual(params, th); };
  const auto my_foot = [&](const VectorXd& th) { return ref::front_foot(params, th); };
  for (const auto& s : mixed_states(kStates)) {
    const Mat35 R = task_jacobian(params, s.theta);
    const Mat25 J = constraint_jacobian(params, s.theta);
    EXPECT_LE(ref::max_abs_diff(R, ref::fd_jacobian(task, s.theta, kJacStep)), kJacTol);
    EXPECT_LE(ref::max_abs_diff(J, ref::fd_jacobian(residual, s.theta, kJacStep)), kJacTol);
    EXPECT_LE(ref::max_abs_diff(J, ref::fd_jacobian(my_foot, s.theta, kJacStep)), kJacTol);
  }
}

TEST_P(KinematicsTest, JacobianRatesMatchTimeDerivative) {
  for (const auto& s : mixed_states(kStates)) {
    const Vec5 tp = s.theta + kJacStep * s.theta_dot, tm = s.theta - kJacStep * s.theta_dot;
    const Mat35 Rdot_fd = (task_jacobian(params, tp) - task_jacobian(params, tm)) / (2.0 * kJacStep);
    const Mat25 Jdot_fd =
        (constraint_jacobian(params, tp) - constraint_jacobian(params, tm)) / (2.0 * kJacStep);
    EXPECT_LE(ref::max_abs_diff(task_jacobian_dot(params, s.theta, s.theta_dot), Rdot_fd), kRateTol);
    EXPECT_LE(ref::max_abs_diff(constraint_jacobian_dot(params, s.theta, s.theta_dot), Jdot_fd), kRateTol);
    // Jdot theta_dot is the velocity part of the foot acceleration, from the reference chain.
    const VectorXd a = ref::fd_second_directional(
        [&](const VectorXd& th) { return ref::front_foot(params, th); }, s.theta, s.theta_dot, ref::kAccStep);
    // Second difference (kAccStep): ~1e-8 per unit |theta_dot|^2 and |theta_dot|^2 < 20; measured 2e-7.
    EXPECT_LE(ref::max_abs_diff(constraint_jacobian_dot(params, s.theta, s.theta_dot) * s.theta_dot, a),
              1e-6);
  }
}

TEST_P(KinematicsTest, JointVelocitySatisfiesTaskAndConstraint) {
  for (int k = 0; k < kStates; ++k) {
    const ref::DspState s = ref::random_dsp_state(params, rng);
    const Mat35 R = task_jacobian(params, s.theta);
    const Mat25 J = constraint_jacobian(params, s.theta);
    EXPECT_LE(ref::max_abs_diff(R * s.theta_dot, s.p_dot), 1e-12);
    EXPECT_LE((J * s.theta_dot).norm(), 1e-12);
  }
}

TEST_P(KinematicsTest, InverseKinematicsRoundTrip) {
  int ok = 0;
  for (int k = 0; k < 200; ++k) {
    const Vec3 p = ref::random_posture(rng);
    const InverseKinematics ik = inverse_kinematics(params, p);
    ASSERT_TRUE(ik.theta.allFinite());
    if (ik.status != KinematicStatus::kOk) {
      // Only legitimately unreachable postures may fail (perturbed lengths can be short).
      EXPECT_TRUE(ik.rear_reach >= 1.0 || ik.front_reach >= 1.0 || ref::min_knee_sine(ik.theta) < 1e-5)
          << "p = " << p.transpose() << ": " << to_string(ik.status);
      continue;
    }
    ++ok;
    // Closed form: acos/atan2 plus a few products, each accurate to ~1e-16.
    EXPECT_LE(ref::max_abs_diff(task_coordinates(params, ik.theta), p), 1e-12) << p.transpose();
    EXPECT_LE(constraint_residual(params, ik.theta).cwiseAbs().maxCoeff(), 1e-12) << p.transpose();
    EXPECT_LE(ref::max_abs_diff(ref::front_foot(params, ik.theta), Vec2(params.L, 0.0)), 1e-12);
    EXPECT_LT(ik.rear_reach, 1.0);
    EXPECT_LT(ik.front_reach, 1.0);
  }
  EXPECT_GE(ok, 50) << "too few reachable postures to test";
}

TEST_P(KinematicsTest, InverseKinematicsReportsUnreachable) {
  const double rear_len = params.l[kRearShank] + params.l[kRearThigh];
  // Hip too high for the rear leg (0.7 m is above l1 + l2 = 0.634 m of Table 1), and hip
  // closer to the rear foot than |l1 - l2|.
  const double close = 0.5 * std::abs(params.l[kRearShank] - params.l[kRearThigh]);
  for (const Vec3& p : {Vec3(0.34, 0.7, 0.0), Vec3(0.34, 1.05 * rear_len, 0.1), Vec3(0.0, 0.0, 0.0),
                        Vec3(close * std::sin(0.2), close * std::cos(0.2), 0.0)}) {
    const InverseKinematics ik = inverse_kinematics(params, p);
    EXPECT_EQ(ik.status, KinematicStatus::kRearLegUnreachable)
        << p.transpose() << ": " << to_string(ik.status);
    EXPECT_TRUE(ik.theta.allFinite()) << p.transpose();
    EXPECT_TRUE(std::isfinite(ik.rear_reach));
  }
  // Hip far behind: the rear leg reaches it, the front leg cannot reach the front foot.
  const Vec3 p_back(-0.05, 0.45, 0.0);
  ASSERT_LT(p_back.head<2>().norm(), rear_len);
  const InverseKinematics ik = inverse_kinematics(params, p_back);
  EXPECT_EQ(ik.status, KinematicStatus::kFrontLegUnreachable);
  EXPECT_TRUE(ik.theta.allFinite());
  EXPECT_GT(ik.front_reach, 1.0);
}

TEST_P(KinematicsTest, InverseKinematicsStraightKneesAreNotOk) {
  const double rear_len = params.l[kRearShank] + params.l[kRearThigh];
  const double front_len = params.l[kFrontThigh] + params.l[kFrontShank];
  const auto check = [&](const Vec3& p, bool expect_not_ok) {
    const InverseKinematics ik = inverse_kinematics(params, p);
    EXPECT_TRUE(ik.theta.allFinite()) << p.transpose();
    EXPECT_TRUE(std::isfinite(ik.rear_reach) && std::isfinite(ik.front_reach));
    if (expect_not_ok) {
      EXPECT_NE(ik.status, KinematicStatus::kOk) << "straight knee accepted at p = " << p.transpose();
    }
    if (ik.status == KinematicStatus::kOk) {
      // Anything accepted must be regular enough for [R; J] to be inverted.
      EXPECT_GE(ref::min_knee_sine(ik.theta), kMinKneeSine) << p.transpose();
    }
  };
  for (double shrink : {0.0, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-10}) {
    // Rear knee straight: hip at distance (l1 + l2)(1 - shrink) from the rear foot.
    const double a = 0.3;
    check(Vec3((1.0 - shrink) * rear_len * std::sin(a), (1.0 - shrink) * rear_len * std::cos(a), 0.0),
          shrink <= 1e-15);
    // Front knee straight: hip at distance (l4 + l5)(1 - shrink) from the front foot.
    const double b = 0.8;
    const Vec3 p(params.L - (1.0 - shrink) * front_len * std::sin(b),
                 (1.0 - shrink) * front_len * std::cos(b), 0.0);
    ASSERT_LT(p.head<2>().norm(), rear_len - 0.02); // the rear leg is comfortably bent
    check(p, shrink <= 1e-15);
  }
}

TEST_P(KinematicsTest, StackedJacobianDeterminant) {
  const Vec5& l = params.l;
  for (const auto& s : mixed_states(kStates)) {
    const Mat5 W = stacked_jacobian(task_jacobian(params, s.theta), constraint_jacobian(params, s.theta));
    const double expected =
        l[0] * l[1] * std::sin(s.theta[0] - s.theta[1]) * l[3] * l[4] * std::sin(s.theta[3] - s.theta[4]);
    // LU determinant of a 5x5 with O(0.3) entries: error ~ 1e-16 * product of row norms ~ 1e-18.
    EXPECT_NEAR(W.determinant(), expected, 1e-15) << s.theta.transpose();
  }
}

TEST_P(KinematicsTest, KneesBendForward) {
  for (int k = 0; k < kStates; ++k) {
    const ref::DspState s = ref::random_dsp_state(params, rng);
    const ref::ChainPoints c = ref::chain_points(params, s.theta);
    const Vec2 rear_foot = Vec2::Zero(), front_foot(params.L, 0.0);
    const Vec2 rear_knee = c.distal.col(kRearShank), hip = c.distal.col(kRearThigh);
    const Vec2 front_knee = c.distal.col(kFrontThigh);
    EXPECT_TRUE(ref::ahead_of_line(rear_knee, hip, rear_foot)) << s.p.transpose();
    EXPECT_TRUE(ref::ahead_of_line(front_knee, hip, front_foot)) << s.p.transpose();
    // The predicate can fail: the knee mirrored across the hip-foot line is behind it.
    const auto mirrored = [](const Vec2& x, const Vec2& a, const Vec2& b) {
      const Vec2 u = (b - a).normalized();
      const Vec2 along = a + (x - a).dot(u) * u;
      return Vec2(2.0 * along - x);
    };
    EXPECT_FALSE(ref::ahead_of_line(mirrored(rear_knee, hip, rear_foot), hip, rear_foot));
    EXPECT_FALSE(ref::ahead_of_line(mirrored(front_knee, hip, front_foot), hip, front_foot));
  }
}

// Table 1 gives d from each link's LOWER joint and both legs are identical: at any posture the
// CoM of every leg link lies at the table's distance from that link's lower end (the front
// leg is traversed from the hip down, so its lower end is its distal joint).
TEST(Table1Params, CentresOfMassSitAtTableDistancesFromLowerJoints) {
  const BipedParams prm = table1_params();
  ref::Rng rng(7);
  for (int k = 0; k < 10; ++k) {
    const ref::DspState s = ref::random_dsp_state(prm, rng);
    const ref::ChainPoints c = ref::chain_points(prm, s.theta);
    const auto dist = [&](int link, const Vec2& joint) { return (c.com.col(link) - joint).norm(); };
    EXPECT_NEAR(dist(kRearShank, c.proximal.col(kRearShank)), 0.189, 1e-12);
    EXPECT_NEAR(dist(kRearThigh, c.proximal.col(kRearThigh)), 0.236, 1e-12);
    EXPECT_NEAR(dist(kTorso, c.proximal.col(kTorso)), 0.282, 1e-12);
    EXPECT_NEAR(dist(kFrontThigh, c.distal.col(kFrontThigh)), 0.236, 1e-12);
    EXPECT_NEAR(dist(kFrontShank, c.distal.col(kFrontShank)), 0.189, 1e-12);
    // The torso points up from the hip, the leg links' lower ends are below their upper ends.
    EXPECT_GT(c.distal(1, kTorso), c.proximal(1, kTorso));
    EXPECT_LT(c.distal(1, kFrontShank), c.proximal(1, kFrontShank));
    EXPECT_GT(c.distal(1, kRearShank), c.proximal(1, kRearShank));
  }
  EXPECT_EQ(prm.m, Vec5(2.23, 5.28, 14.79, 5.28, 2.23));
  EXPECT_EQ(prm.l, Vec5(0.332, 0.302, 0.486, 0.302, 0.332));
  EXPECT_EQ(prm.I, Vec5::Constant(3.30e-2));
  EXPECT_EQ(prm.L, 0.68);
}

INSTANTIATE_TEST_SUITE_P(ParamVariants, KinematicsTest, ::testing::Range(0, ref::kNumVariants),
                         ref::variant_name);

} // namespace
} // namespace bipedmc
