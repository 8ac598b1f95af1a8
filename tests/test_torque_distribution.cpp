// The null-space torque distributions (src/control/torque_distribution.hpp):
//  * every distribution gives the model the commanded acceleration (C (T - H) + B p_dot = p_ddot);
//  * the planned ground forces are the KKT solution's, and front + rear is the total force
//    the whole-body momentum balance needs (independent of the distribution);
//  * friction-optimal needs exactly the CoM bound |F_x| / F_y at both feet, and no torque of
//    the null space does better; min-actuator-torque is first-order optimal in tau;
//  * in closed loop with an exact model, p(t) is the same for every distribution while the
//    ground reactions differ.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "control/torque_distribution.hpp"
#include "io/study_file.hpp"
#include "model/actuation.hpp"
#include "model/contact.hpp"
#include "model_reference.hpp"
#include "sim/simulate.hpp"

namespace bipedmc {
namespace {

constexpr int kStates = 25;
constexpr TorqueDistribution kAll[] = {TorqueDistribution::kPseudoInverse,
                                       TorqueDistribution::kFrictionOptimal,
                                       TorqueDistribution::kMinActuatorTorque};

/// Actuated torques tau_a (rear ankle excluded: it is passive and exactly 0).
Vec5 actuated(const Vec5& T) {
  return actuator_from_generalized(T).tail<5>();
}

/// An orthonormal basis of the null space of C (5 x 2), from the projector I - C^+ C.
Mat52 null_space(const Mat35& C) {
  const Mat5 Pn = Mat5::Identity() - C.transpose() * (C * C.transpose()).llt().solve(C);
  Eigen::SelfAdjointEigenSolver<Mat5> eig(Pn);
  return eig.eigenvectors().rightCols<2>(); // eigenvalue 1 twice, 0 three times
}

struct Case {
  ref::DspState s;
  ReducedDynamics rd;
  Vec3 p_ddot; ///< commanded acceleration
};

class DistributionTest : public ref::VariantTest {
protected:
  Case draw() {
    Case c;
    c.s = ref::random_dsp_state(params, rng);
    evaluate_reduced_dynamics(model, c.s.theta, c.s.theta_dot, c.rd);
    c.p_ddot = Vec3(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-5.0, 5.0));
    return c;
  }
  Vec5 torque(TorqueDistribution d, const Case& c, double share, DistributionInfo* info = nullptr) {
    return distribute_torque(d, share, model, c.rd, c.s.theta, c.s.theta_dot, c.s.p_dot, c.p_ddot, info);
  }
};

TEST_P(DistributionTest, EveryDistributionGivesTheCommandedAcceleration) {
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    for (TorqueDistribution d : kAll) {
      const Vec5 T = torque(d, c, 0.05);
      const Vec3 a = reduced_acceleration(c.rd, c.s.p_dot, T);
      EXPECT_LT((a - c.p_ddot).norm(), 1e-9 * (1.0 + c.p_ddot.norm())) << to_string(d) << ", state " << k;
    }
  }
}

TEST_P(DistributionTest, PseudoInverseIsThePapersChoice) {
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    const Vec5 expected = c.rd.h + pseudo_inverse_apply(c.rd.C, c.p_ddot - c.rd.B * c.s.p_dot);
    EXPECT_LT((torque(TorqueDistribution::kPseudoInverse, c, 0.05) - expected).norm(),
              1e-12 * expected.norm());
  }
}

TEST_P(DistributionTest, PlannedForcesAreTheKktSolutionAndBalanceTheMomentum) {
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    for (TorqueDistribution d : kAll) {
      DistributionInfo info;
      const Vec5 T = torque(d, c, 0.05, &info);
      const KktSolution kkt = solve_kkt(model, c.s.theta, c.s.theta_dot, T);
      EXPECT_LT((info.lambda - kkt.lambda).norm(), 1e-8 * kkt.lambda.norm()) << to_string(d);
      const Vec2 a_com = com_acceleration(model, c.s.theta, c.s.theta_dot, kkt.theta_ddot);
      const Vec2 rear = rear_ground_reaction(model, a_com, kkt.lambda);
      EXPECT_LT((rear + kkt.lambda - info.F_total).norm(), 1e-8 * info.F_total.norm()) << to_string(d);
    }
  }
}

TEST_P(DistributionTest, FrictionOptimalNeedsExactlyTheComBoundAndNothingDoesBetter) {
  const double share = 0.05;
  int unclamped = 0;
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    DistributionInfo info;
    const Vec5 T = torque(TorqueDistribution::kFrictionOptimal, c, share, &info);
    ASSERT_GT(info.F_total.y(), 0.0);
    const double bound = friction_ratio(info.F_total);
    const Vec2 rear = info.F_total - info.lambda;
    EXPECT_GE(info.load_share, share - 1e-12);
    EXPECT_LE(info.load_share, 1.0 - share + 1e-12);
    if (info.share_clamped) continue;
    ++unclamped;
    // Both feet at the ratio of the total force.
    EXPECT_NEAR(friction_ratio(info.lambda), bound, 1e-9 * (1.0 + bound));
    EXPECT_NEAR(friction_ratio(rear), bound, 1e-9 * (1.0 + bound));
    // No null-space torque needs less: sum |F_x,i| >= |F_x| while the normal forces add up.
    const Mat52 N = null_space(c.rd.C);
    const FrontForceMap map = front_force_map(c.rd, c.s.p_dot);
    for (int j = 0; j < 200; ++j) {
      const Vec2 z(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0));
      const Vec2 lam = map.lambda_0 - map.G * (T + N * z);
      const double mu = std::max(friction_ratio(lam), friction_ratio(Vec2(info.F_total - lam)));
      EXPECT_GE(mu, bound * (1.0 - 1e-12));
    }
  }
  EXPECT_GT(unclamped, kStates / 2) << "the load-share bound was active in most states";
}

TEST_P(DistributionTest, MinActuatorTorqueIsFirstOrderOptimalInTheNullSpace) {
  int unclamped = 0;
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    DistributionInfo info;
    const Vec5 T = torque(TorqueDistribution::kMinActuatorTorque, c, 0.0, &info);
    const Vec5 T_pinv = torque(TorqueDistribution::kPseudoInverse, c, 0.0);
    const double cost = actuated(T).squaredNorm();
    EXPECT_LE(cost, actuated(T_pinv).squaredNorm() * (1.0 + 1e-12));
    if (info.share_clamped) continue;
    ++unclamped;
    // d/dz ||tau(T + N z)||^2 = 2 (P^-1 N)^T tau = 0 at the optimum; any step costs more.
    const Mat52 N = null_space(c.rd.C);
    for (int j = 0; j < 2; ++j) {
      const Vec5 tau_n = actuated(N.col(j));
      EXPECT_LT(std::abs(actuated(T).dot(tau_n)), 1e-9 * actuated(T).norm() * tau_n.norm());
      EXPECT_GT(actuated(Vec5(T + 0.1 * N.col(j))).squaredNorm(), cost);
      EXPECT_GT(actuated(Vec5(T - 0.1 * N.col(j))).squaredNorm(), cost);
    }
  }
  EXPECT_GT(unclamped, 0);
}

TEST_P(DistributionTest, ActiveLoadShareBoundHoldsExactly) {
  // With min_load_share = 0.45 each foot must carry 45-55 % of the weight: mostly active.
  const double share = 0.45;
  int clamped = 0;
  for (int k = 0; k < kStates; ++k) {
    const Case c = draw();
    for (TorqueDistribution d :
         {TorqueDistribution::kFrictionOptimal, TorqueDistribution::kMinActuatorTorque}) {
      DistributionInfo info;
      const Vec5 T = torque(d, c, share, &info);
      EXPECT_GE(info.load_share, share - 1e-9) << to_string(d);
      EXPECT_LE(info.load_share, 1.0 - share + 1e-9) << to_string(d);
      EXPECT_LT((reduced_acceleration(c.rd, c.s.p_dot, T) - c.p_ddot).norm(), 1e-9 * (1.0 + c.p_ddot.norm()));
      if (info.share_clamped) {
        ++clamped;
        EXPECT_TRUE(std::abs(info.load_share - share) < 1e-9 ||
                    std::abs(info.load_share - (1.0 - share)) < 1e-9);
        if (d == TorqueDistribution::kFrictionOptimal) { // still parallel: ratio of the total force
          EXPECT_NEAR(friction_ratio(info.lambda), friction_ratio(info.F_total), 1e-9);
        }
      }
    }
  }
  EXPECT_GT(clamped, 0);
}

TEST_P(DistributionTest, ActuatedMapIsTheInverseOfTheActuatorMap) {
  const Mat5 P = actuated_to_generalized();
  for (int k = 0; k < 10; ++k) {
    const Vec5 T = rng.uniform5(-50.0, 50.0);
    EXPECT_LT((P * actuated(T) - T).norm(), 1e-12 * T.norm());
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, DistributionTest, ::testing::Range(0, ref::kNumVariants),
                         ref::variant_name);

// ---------------------------------------------------------------------------------------
// Closed loop: the distribution must not change the motion of an exactly known robot.

StudyConfig nominal_with(TorqueDistribution d) {
  StudyConfig s = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/nominal.toml");
  s.controller.distribution = d;
  return s;
}

class ClosedLoopDistribution : public ::testing::TestWithParam<TorqueDistribution> {};

TEST_P(ClosedLoopDistribution, SameMotionOtherGroundReactions) {
  const SimulationResult base = simulate(nominal_with(TorqueDistribution::kPseudoInverse));
  const SimulationResult r = simulate(nominal_with(GetParam()));
  ASSERT_EQ(base.status, SimStatus::kOk) << base.message;
  ASSERT_EQ(r.status, SimStatus::kOk) << r.message;
  ASSERT_EQ(r.t.size(), base.t.size());
  // Same p(t) to the integration tolerance (1e-7): both track the same reference exactly.
  EXPECT_LT((r.p - base.p).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((r.p_dot - base.p_dot).cwiseAbs().maxCoeff(), 1e-6);
  // The CoM bound depends on the motion only.
  EXPECT_LT((r.mu_com_bound - base.mu_com_bound).cwiseAbs().maxCoeff(), 1e-6);
  // The total ground force is that of the motion; its split is not.
  EXPECT_LT(((r.grf_front + r.grf_rear) - (base.grf_front + base.grf_rear)).cwiseAbs().maxCoeff(), 1e-4);
  const double moved = (r.grf_front - base.grf_front).cwiseAbs().maxCoeff();
  switch (GetParam()) {
  case TorqueDistribution::kPseudoInverse: EXPECT_EQ(moved, 0.0); break;
  case TorqueDistribution::kFrictionOptimal:
    EXPECT_GT(moved, 1.0);
    // The CoM bound is reached (exact model: planned forces are the plant's).
    EXPECT_NEAR(r.mu_required.maxCoeff(), r.mu_com_bound.maxCoeff(), 1e-6);
    EXPECT_LT(r.mu_required.maxCoeff(), base.mu_required.maxCoeff());
    break;
  case TorqueDistribution::kMinActuatorTorque:
    EXPECT_GT(moved, 1.0);
    EXPECT_LT(r.tau.squaredNorm(), base.tau.squaredNorm());
    break;
  }
}

INSTANTIATE_TEST_SUITE_P(All, ClosedLoopDistribution, ::testing::ValuesIn(kAll),
                         [](const ::testing::TestParamInfo<TorqueDistribution>& info) {
                           return std::string(to_string(info.param));
                         });

} // namespace
} // namespace bipedmc
