// Independent checks of src/model/constrained_dynamics and src/model/contact: the reduced
// form (13) against the KKT form of (2), and both ground forces against a floating-base
// reference (rear foot position as two extra coordinates, 4 contact constraints) whose
// multipliers are the two ground forces.
#include <cmath>

#include <gtest/gtest.h>

#include "model/constrained_dynamics.hpp"
#include "model/contact.hpp"
#include "model/dynamics.hpp"
#include "model/kinematics.hpp"
#include "model_reference.hpp"

namespace bipedmc {
namespace {

using ref::VectorXd;

constexpr int kStates = 30;
constexpr double kTorqueRange = 20.0; // random T in [-20, 20] N m

/// |a - b| <= tol |b| (relative, for quantities that are never close to zero here).
template <class A, class B>::testing::AssertionResult RelNear(const A& a, const B& b, double tol) {
  const double err = (VectorXd(a) - VectorXd(b)).norm(), scale = VectorXd(b).norm();
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "relative error " << err / scale << " > " << tol << "\n  got      " << VectorXd(a).transpose()
         << "\n  expected " << VectorXd(b).transpose();
}

struct Sample {
  ref::DspState s;
  Vec5 T;
  KktSolution kkt;
};

class ConstrainedDynamicsTest : public ref::VariantTest {
protected:
  Sample sample() {
    Sample x;
    x.s = ref::random_dsp_state(params, rng);
    x.T = rng.uniform5(-kTorqueRange, kTorqueRange);
    x.kkt = solve_kkt(model, x.s.theta, x.s.theta_dot, x.T);
    return x;
  }
  /// Acceleration of a reference point function f(theta) along the trajectory through
  /// (theta, theta_dot, theta_ddot): second central difference in time of
  /// f(theta + t theta_dot + t^2/2 theta_ddot).  Only even powers of t survive, so
  /// a(h) = a + c h^2 + O(h^4); Richardson extrapolation (4 a(h) - a(2h)) / 3 removes c h^2.
  /// Measured: a(h) alone is off by ~1e-5 m/s^2 at h = 1e-4 s (|theta_ddot| up to ~200 rad/s^2),
  /// the extrapolation at h = 3e-4 s by < 1e-8 m/s^2 (round-off 4 eps |f| / h^2 ~ 3e-9).
  template <class F>
  static VectorXd trajectory_acceleration(const F& f, const Vec5& th, const Vec5& thd, const Vec5& thdd) {
    const VectorXd f0 = f(th);
    const auto second_difference = [&](double h) {
      const VectorXd fp = f(Vec5(th + h * thd + 0.5 * h * h * thdd));
      const VectorXd fm = f(Vec5(th - h * thd + 0.5 * h * h * thdd));
      return VectorXd((fp - 2.0 * f0 + fm) / (h * h));
    };
    constexpr double h = 3e-4;
    return (4.0 * second_difference(h) - second_difference(2.0 * h)) / 3.0;
  }
};

TEST_P(ConstrainedDynamicsTest, ReducedDynamicsMatchesKkt) {
  ReducedDynamics rd;
  for (int k = 0; k < kStates; ++k) {
    const Sample x = sample();
    const Vec5 &th = x.s.theta, &thd = x.s.theta_dot;
    evaluate_reduced_dynamics(model, th, thd, rd);
    const Vec3 p_dot = task_jacobian(params, th) * thd;
    // Both forms are exact linear algebra on the same D, H, J; [R; J], D and the KKT matrix have
    // condition numbers < 1e4 at these postures, so they agree to ~1e-12 relative.
    const Vec3 p_ddot = reduced_acceleration(rd, p_dot, x.T);
    const Vec3 p_ddot_kkt = rd.R * x.kkt.theta_ddot + rd.Rdot * thd;
    EXPECT_TRUE(RelNear(p_ddot, p_ddot_kkt, 1e-9));
    EXPECT_TRUE(RelNear(constraint_force(rd, p_dot, x.T), x.kkt.lambda, 1e-9));
    EXPECT_TRUE(RelNear(joint_acceleration(rd, thd, p_ddot), x.kkt.theta_ddot, 1e-9));
    // The KKT solution satisfies (2a) and the differentiated constraint (7).
    const Vec5 residual = rd.D * x.kkt.theta_ddot + rd.h - rd.J.transpose() * x.kkt.lambda - x.T;
    const double scale = x.T.norm() + rd.h.norm() + (rd.J.transpose() * x.kkt.lambda).norm();
    EXPECT_LE(residual.norm(), 1e-12 * scale);
    EXPECT_LE((rd.J * x.kkt.theta_ddot + rd.Jdot * thd).norm(),
              1e-12 * (rd.Jdot * thd).norm() + 1e-12 * x.kkt.theta_ddot.norm());
  }
}

TEST_P(ConstrainedDynamicsTest, KktMatchesFloatingBaseReference) {
  for (int k = 0; k < kStates; ++k) {
    const Sample x = sample();
    const ref::FloatingSolution fb = ref::solve_floating_reference(params, x.s.theta, x.s.theta_dot, x.T);
    // Reference built from finite differences: M to ~1e-10, the velocity terms to ~1e-7
    // (kAccStep, |theta_dot|^2 ~ 10), propagated through a KKT system of condition < 1e4.
    // The rear-foot constraints are linear in (x0, y0): exact up to round-off.
    EXPECT_LE(fb.q_ddot.head<2>().norm(), 1e-9) << "the rear foot must stay fixed";
    EXPECT_TRUE(RelNear(fb.q_ddot.tail<kNumLinks>(), x.kkt.theta_ddot, 1e-6));
    EXPECT_TRUE(RelNear(fb.front_force, x.kkt.lambda, 1e-6));
    // Reduced coordinates from the reference: p_ddot = d^2/dt^2 of the reference hip and theta_3.
    ReducedDynamics rd;
    evaluate_reduced_dynamics(model, x.s.theta, x.s.theta_dot, rd);
    const Vec3 p_ddot = reduced_acceleration(rd, x.s.p_dot, x.T);
    // Entirely from the reference: its theta_ddot and its hip position.
    const Vec5 thdd_ref = fb.q_ddot.tail<kNumLinks>();
    const VectorXd hip_acc = trajectory_acceleration([&](const Vec5& th) { return ref::hip(params, th); },
                                                     x.s.theta, x.s.theta_dot, thdd_ref);
    const Vec3 p_ddot_ref(hip_acc[0], hip_acc[1], fb.q_ddot[2 + kTorso]);
    EXPECT_TRUE(RelNear(p_ddot, p_ddot_ref, 1e-6));
  }
}

TEST_P(ConstrainedDynamicsTest, ComJacobianMatchesFiniteDifferences) {
  // Central differences at h = 1e-6 of positions |r| < 1.5 m: error ~ 2e-10.
  constexpr double h = 1e-6;
  for (const auto& s : mixed_states(kStates)) {
    const Vec5& th = s.theta;
    const Mat25 Jc = com_jacobian(model, th);
    EXPECT_LE(ref::max_abs_diff(
                  Jc, ref::fd_jacobian([&](const VectorXd& t) { return com_position(params, t); }, th, h)),
              1e-9);
    EXPECT_LE(ref::max_abs_diff(
                  Jc, ref::fd_jacobian([&](const VectorXd& t) { return ref::body_com(params, t); }, th, h)),
              1e-9);
  }
}

TEST_P(ConstrainedDynamicsTest, WholeBodyMomentumBalance) {
  const double M = params.total_mass();
  const Vec2 up(0.0, 1.0);
  for (int k = 0; k < kStates; ++k) {
    const Sample x = sample();
    // Independent CoM acceleration: the reference CoM differenced in time along the trajectory.
    const Vec2 a_fd = trajectory_acceleration([&](const Vec5& th) { return ref::body_com(params, th); },
                                              x.s.theta, x.s.theta_dot, x.kkt.theta_ddot);
    const Vec2 a_com = com_acceleration(model, x.s.theta, x.s.theta_dot, x.kkt.theta_ddot);
    // Error budget of trajectory_acceleration < 1e-8 m/s^2 (|a| ~ 1-10 m/s^2).
    EXPECT_LE((a_com - a_fd).norm(), 1e-7) << a_com.transpose() << " vs " << a_fd.transpose();

    const Vec2 F_rear = rear_ground_reaction(model, a_com, x.kkt.lambda);
    // Newton: F_rear + F_front = M (a_com + g y), with a_com from the reference: M < 40 kg
    // times the 1e-8 m/s^2 budget, forces of ~300 N.
    EXPECT_LE((F_rear + x.kkt.lambda - M * (a_fd + params.g * up)).norm(), 1e-5);

    // Independent rear force: multiplier of the rear-foot constraint of the floating reference.
    const ref::FloatingSolution fb = ref::solve_floating_reference(params, x.s.theta, x.s.theta_dot, x.T);
    EXPECT_TRUE(RelNear(F_rear, fb.rear_force, 1e-6));
    EXPECT_TRUE(RelNear(x.kkt.lambda, fb.front_force, 1e-6));
    // A wrong gravity direction in the balance is caught (it is off by 2 M g ~ 600 N).
    const Vec2 F_rear_wrong = M * (a_com - params.g * up) - x.kkt.lambda;
    EXPECT_FALSE(RelNear(F_rear_wrong, fb.rear_force, 1e-6));
  }
}

INSTANTIATE_TEST_SUITE_P(ParamVariants, ConstrainedDynamicsTest, ::testing::Range(0, ref::kNumVariants),
                         ref::variant_name);

} // namespace
} // namespace bipedmc
