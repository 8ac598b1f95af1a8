// Independent checks of src/model/dynamics (the open chain (A1)-(A3)) against the reference
// model of model_reference.hpp, plus energy conservation of the free and the constrained chain.
#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "model/constrained_dynamics.hpp"
#include "model/dynamics.hpp"
#include "model/kinematics.hpp"
#include "model_reference.hpp"

namespace bipedmc {
namespace {

using ref::MatrixXd;
using ref::VectorXd;

constexpr int kStates = 30;

class DynamicsTest : public ref::VariantTest {
protected:
  ref::Chain chain{params, /*floating=*/false};

  /// Free chain (rear foot pinned, front foot free, T = 0): x = (theta, theta_dot).
  /// gravity_sign = -1 integrates the paper's printed (A3), G = +g_i sin(theta_i).
  VectorXd free_rhs(const VectorXd& x, double gravity_sign) const {
    const Vec5 th = x.head<kNumLinks>(), thd = x.tail<kNumLinks>();
    const Vec5 rhs = -coriolis_matrix(model, th, thd) * thd - gravity_sign * gravity_vector(model, th);
    return ref::concat(thd, mass_matrix(model, th).llt().solve(rhs));
  }

  /// Largest |E(t) - E(0)| / max_t T(t) over 0.5 s of free motion, with the reference energy.
  double free_chain_drift(const ref::FreeState& s0, double gravity_sign) const {
    constexpr double dt = 5e-5, t_end = 0.5;
    VectorXd x = ref::concat(s0.theta, s0.theta_dot);
    const double E0 = chain.energy(x.head<kNumLinks>(), x.tail<kNumLinks>());
    double max_dE = 0.0, max_T = 0.0;
    const int steps = static_cast<int>(std::lround(t_end / dt));
    for (int k = 1; k <= steps; ++k) {
      x = ref::rk4_step([&](const VectorXd& y) { return free_rhs(y, gravity_sign); }, x, dt);
      if (k % 25 == 0) {
        const VectorXd th = x.head<kNumLinks>(), thd = x.tail<kNumLinks>();
        max_T = std::max(max_T, chain.kinetic(th, thd));
        max_dE = std::max(max_dE, std::abs(chain.energy(th, thd) - E0));
        // The model's own energy functions must agree with the reference along the way.
        EXPECT_NEAR(kinetic_energy(model, th, thd) + potential_energy(model, th), chain.energy(th, thd),
                    1e-8 * (1.0 + max_T));
      }
    }
    return max_dE / max_T;
  }
};

TEST_P(DynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  for (const auto& s : mixed_states(kStates)) {
    const Mat5 D = mass_matrix(model, s.theta);
    EXPECT_EQ(ref::max_abs_diff(D, D.transpose()), 0.0);
    EXPECT_EQ(D.llt().info(), Eigen::Success);
    const double min_eig = Eigen::SelfAdjointEigenSolver<Mat5>(D).eigenvalues().minCoeff();
    EXPECT_GT(min_eig, 0.0) << s.theta.transpose();
  }
}

TEST_P(DynamicsTest, MassMatrixIsKineticEnergyHessian) {
  for (const auto& s : mixed_states(kStates)) {
    // T is quadratic in theta_dot, so the central second difference with a large step
    // (delta = 0.5 rad/s) has no truncation error; the reference T itself carries the
    // velocity error ~ 2e-11 relative (kPosStep), i.e. ~ 1e-10 J, divided by delta^2.
    constexpr double delta = 0.5;
    const auto T = [&](const Vec5& v) { return chain.kinetic(s.theta, v); };
    Mat5 hess;
    for (int i = 0; i < kNumLinks; ++i) {
      for (int j = 0; j < kNumLinks; ++j) {
        const Vec5 ei = delta * Vec5::Unit(i), ej = delta * Vec5::Unit(j);
        const Vec5& v = s.theta_dot;
        hess(i, j) =
            (T(v + ei + ej) - T(v + ei - ej) - T(v - ei + ej) + T(v - ei - ej)) / (4.0 * delta * delta);
      }
    }
    const Mat5 D = mass_matrix(model, s.theta);
    EXPECT_LE(ref::max_abs_diff(D, hess), 1e-8) << s.theta.transpose();
    EXPECT_LE(ref::max_abs_diff(D, chain.mass(s.theta)), 1e-8) << s.theta.transpose();
    EXPECT_NEAR(kinetic_energy(model, s.theta, s.theta_dot), T(s.theta_dot), 1e-9);
  }
}

TEST_P(DynamicsTest, GravityIsPotentialGradient) {
  // Central differences of V (|V| < 200 J) at h = 1e-5: truncation h^2/6 |V'''| ~ 3e-9
  // (|V'''| < sum g_i ~ 200 N m), round-off eps |V| / h ~ 2e-9; measured < 5e-9.
  constexpr double h = 1e-5, tol = 1e-7;
  for (const auto& s : mixed_states(kStates)) {
    const Vec5 G = gravity_vector(model, s.theta);
    const VectorXd grad_model =
        ref::fd_gradient([&](const VectorXd& th) { return potential_energy(model, th); }, s.theta, h);
    const VectorXd grad_ref =
        ref::fd_gradient([&](const VectorXd& th) { return chain.potential(th); }, s.theta, h);
    EXPECT_LE(ref::max_abs_diff(G, grad_model), tol);
    EXPECT_LE(ref::max_abs_diff(G, grad_ref), tol);
    EXPECT_NEAR(potential_energy(model, s.theta), chain.potential(s.theta), 1e-12);
    // The paper's printed (A3), G = +g_i sin(theta_i), fails this test.
    EXPECT_GT(ref::max_abs_diff(-G, grad_ref), 1.0);
  }
}

TEST_P(DynamicsTest, CoriolisMatchesChristoffelSymbols) {
  constexpr double h = 1e-6;
  for (const auto& s : mixed_states(kStates)) {
    // dD/dtheta_k by central differences of mass_matrix: entries |D| < 5 kg m^2, truncation
    // h^2/6 * 5 ~ 1e-12, round-off eps * 5 / h ~ 1e-9.
    std::array<Mat5, kNumLinks> dD;
    for (int k = 0; k < kNumLinks; ++k) {
      const Vec5 e = h * Vec5::Unit(k);
      dD[k] = (mass_matrix(model, s.theta + e) - mass_matrix(model, s.theta - e)) / (2.0 * h);
    }
    const Vec5& w = s.theta_dot;
    Vec5 c = Vec5::Zero();
    for (int i = 0; i < kNumLinks; ++i)
      for (int j = 0; j < kNumLinks; ++j)
        for (int k = 0; k < kNumLinks; ++k)
          c[i] += 0.5 * (dD[k](i, j) + dD[j](i, k) - dD[i](j, k)) * w[j] * w[k];
    const Mat5 H = coriolis_matrix(model, s.theta, w);
    // 25 terms of ~1e-9 times |w|^2 < 20.
    EXPECT_LE(ref::max_abs_diff(H * w, c), 1e-6) << s.theta.transpose();
    // Fully independent: sum_j m_j J_j^T (Jdot_j theta_dot) of the reference chain.  Error
    // ~ m l |w|^2 * 2e-8 (kAccStep) < 1e-5 N m.
    EXPECT_LE(ref::max_abs_diff(H * w, chain.velocity_forces(s.theta, w)), 1e-5) << s.theta.transpose();
    // Passivity: Ddot - 2H is skew-symmetric (Ddot by central differences along theta_dot).
    const Mat5 Ddot = (mass_matrix(model, s.theta + h * w) - mass_matrix(model, s.theta - h * w)) / (2.0 * h);
    const Mat5 N = Ddot - 2.0 * H;
    EXPECT_LE(ref::max_abs_diff(N, -N.transpose()), 1e-8);
  }
}

TEST_P(DynamicsTest, BiasForcesAreCoriolisPlusGravity) {
  for (const auto& s : mixed_states(kStates)) {
    const Vec5 expected =
        coriolis_matrix(model, s.theta, s.theta_dot) * s.theta_dot + gravity_vector(model, s.theta);
    // Same terms summed in a different order: a few ulps of |G| ~ 100.
    EXPECT_LE(ref::max_abs_diff(bias_forces(model, s.theta, s.theta_dot), expected), 1e-12);
  }
}

TEST_P(DynamicsTest, FreeChainConservesEnergy) {
  // The free chain whips the light shanks up to ~50 rad/s within 0.5 s.  RK4's energy error
  // scales as (omega dt)^4: measured ~1e-8 of max T at dt = 1e-4 s, ~7e-10 at dt = 5e-5 s (used).
  // The reference energy itself is accurate to ~2e-10 of max T (velocities by central differences).
  for (int trial = 0; trial < 2; ++trial) {
    const ref::FreeState s0 = ref::random_free_state(rng);
    EXPECT_LT(free_chain_drift(s0, +1.0), 1e-8) << s0.theta.transpose();
  }
}

TEST_P(DynamicsTest, FlippedGravitySignBreaksEnergyConservation) {
  // With the paper's printed (A3) the integrator conserves T - V instead of T + V.
  const ref::FreeState s0 = ref::random_free_state(rng);
  EXPECT_GT(free_chain_drift(s0, -1.0), 1e-2);
}

/// DSP: RK4 on x = (theta, theta_dot, W) with theta_ddot from solve_kkt and W_dot = T . theta_dot,
/// so E - W is conserved.  Stops early if a knee approaches the straight (singular) posture.
struct ConstrainedRun {
  double max_rel_energy_error = 0.0;
  double max_residual = 0.0;
  double max_velocity_residual = 0.0;
  double duration = 0.0;
};

ConstrainedRun run_constrained(const BipedModel& model, const ref::Chain& chain, const ref::DspState& s0,
                               const Vec5& T) {
  constexpr double dt = 1e-5, t_end = 0.15;
  const BipedParams& prm = model.params;
  const auto rhs = [&](const VectorXd& x) {
    const Vec5 th = x.head<kNumLinks>(), thd = x.segment<kNumLinks>(kNumLinks);
    VectorXd dx(2 * kNumLinks + 1);
    dx.head<kNumLinks>() = thd;
    dx.segment<kNumLinks>(kNumLinks) = solve_kkt(model, th, thd, T).theta_ddot;
    dx[2 * kNumLinks] = T.dot(thd);
    return dx;
  };
  VectorXd x(2 * kNumLinks + 1);
  x << s0.theta, s0.theta_dot, 0.0;
  const double E0 = chain.energy(s0.theta, s0.theta_dot);
  ConstrainedRun run;
  double max_T = chain.kinetic(s0.theta, s0.theta_dot);
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 1; k <= steps; ++k) {
    x = ref::rk4_step(rhs, x, dt);
    const Vec5 th = x.head<kNumLinks>(), thd = x.segment<kNumLinks>(kNumLinks);
    if (k % 100 == 0 || k == steps) {
      const double Tk = chain.kinetic(th, thd);
      max_T = std::max(max_T, Tk);
      run.max_rel_energy_error =
          std::max(run.max_rel_energy_error, std::abs(Tk + chain.potential(th) - x[10] - E0));
      run.max_residual = std::max(run.max_residual, constraint_residual(prm, th).cwiseAbs().maxCoeff());
      run.max_velocity_residual =
          std::max(run.max_velocity_residual, (constraint_jacobian(prm, th) * thd).cwiseAbs().maxCoeff());
    }
    run.duration = k * dt;
    if (ref::min_knee_sine(th) < 0.02) break;
  }
  run.max_rel_energy_error /= max_T;
  return run;
}

TEST_P(DynamicsTest, ConstrainedChainConservesEnergy) {
  // RK4 at dt = 1e-5 s: integration error ~ (omega dt)^4 ~ 1e-16 per unit time, so the drift of
  // E and of Phi is dominated by round-off accumulated over 15000 steps (~1e-12).
  const ref::DspState s0 = ref::random_dsp_state(params, rng);
  const ConstrainedRun run = run_constrained(model, chain, s0, Vec5::Zero());
  EXPECT_GT(run.duration, 0.05) << "the posture became singular too early to be a useful test";
  EXPECT_LT(run.max_rel_energy_error, 1e-8);
  EXPECT_LT(run.max_residual, 1e-8);
  EXPECT_LT(run.max_velocity_residual, 1e-8);
}

TEST_P(DynamicsTest, ConstrainedChainWorkEnergyBalance) {
  // Constant torques: E(t) - E(0) = integral of T . theta_dot; the constraint force does no work.
  const ref::DspState s0 = ref::random_dsp_state(params, rng);
  const Vec5 T = rng.uniform5(-5.0, 5.0);
  const ConstrainedRun run = run_constrained(model, chain, s0, T);
  EXPECT_GT(run.duration, 0.05);
  EXPECT_LT(run.max_rel_energy_error, 1e-8);
  EXPECT_LT(run.max_residual, 1e-8);
}

INSTANTIATE_TEST_SUITE_P(ParamVariants, DynamicsTest, ::testing::Range(0, ref::kNumVariants),
                         ref::variant_name);

} // namespace
} // namespace bipedmc
