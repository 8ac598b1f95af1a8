// Independent reference model of the five-link biped for the verification tests.
//
// Nothing here uses the model's closed forms (p_ij, g_i, the analytic Jacobians):
// positions come from an explicit walk over the kinematic tree, velocities and
// Jacobians from central finite differences of those positions, the kinetic energy
// from 1/2 sum m |r_dot|^2 + 1/2 sum I theta_dot^2, the potential from sum m g y, and
// the equations of motion from the Newton-Euler (Kane) form
//   sum_j m_j J_j^T (J_j q_ddot + Jdot_j q_dot) + sum_j I_j w_j w_j^T q_ddot + dV/dq = Q.
// The same code handles the pinned chain (q = theta, 5 coordinates) and a floating
// chain whose rear foot tip is free (q = (x0, y0, theta), 7 coordinates), which yields
// both ground forces as Lagrange multipliers.
//
// The only model functions used are the ones under test that define a state:
// inverse_kinematics and joint_velocity (to sample DSP-feasible states), and
// perturbed / validate for the parameter variants.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "model/biped_model.hpp"
#include "model/biped_params.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"

namespace bipedmc::ref {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ---------------------------------------------------------------------------------------------
// Finite differences
// ---------------------------------------------------------------------------------------------

/// Central-difference Jacobian of f: R^n -> R^m at x; error O(h^2) + O(eps |f| / h).
template <class F> MatrixXd fd_jacobian(const F& f, const VectorXd& x, double h) {
  const VectorXd f0 = f(x);
  MatrixXd Jac(f0.size(), x.size());
  for (int k = 0; k < x.size(); ++k) {
    VectorXd xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    Jac.col(k) = (VectorXd(f(xp)) - VectorXd(f(xm))) / (2.0 * h);
  }
  return Jac;
}

/// Central-difference gradient of a scalar f at x.
template <class F> VectorXd fd_gradient(const F& f, const VectorXd& x, double h) {
  VectorXd grad(x.size());
  for (int k = 0; k < x.size(); ++k) {
    VectorXd xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    grad[k] = (f(xp) - f(xm)) / (2.0 * h);
  }
  return grad;
}

/// Directional derivatives along v use the unit vector u = v / |v| and rescale, so that the
/// step and the error budget do not depend on |v|.
/// First directional derivative (df/dx) v = |v| (f(x + h u) - f(x - h u)) / 2h + O(h^2).
template <class F> VectorXd fd_directional(const F& f, const VectorXd& x, const VectorXd& v, double h) {
  const double n = v.norm();
  if (n == 0.0) return VectorXd::Zero(VectorXd(f(x)).size());
  const VectorXd u = v / n;
  return n * (VectorXd(f(x + h * u)) - VectorXd(f(x - h * u))) / (2.0 * h);
}

/// Second directional derivative v^T (d2f/dx2) v = |v|^2 (f(x + h u) - 2 f(x) + f(x - h u)) / h^2,
/// i.e. Jdot v, the velocity-dependent acceleration of a point.  Error: truncation
/// |v|^2 h^2/12 |f''''| and round-off 4 eps |f| |v|^2 / h^2.
template <class F>
VectorXd fd_second_directional(const F& f, const VectorXd& x, const VectorXd& v, double h) {
  const double n = v.norm();
  const VectorXd f0 = f(x);
  if (n == 0.0) return VectorXd::Zero(f0.size());
  const VectorXd u = v / n;
  return n * n * (VectorXd(f(x + h * u)) - 2.0 * f0 + VectorXd(f(x - h * u))) / (h * h);
}

/// Largest absolute entry of a - b.
template <class A, class B> double max_abs_diff(const A& a, const B& b) {
  return (MatrixXd(a) - MatrixXd(b)).cwiseAbs().maxCoeff();
}

/// One classical Runge-Kutta step of x_dot = f(x).
template <class F> VectorXd rk4_step(const F& f, const VectorXd& x, double dt) {
  const VectorXd k1 = f(x);
  const VectorXd k2 = f(x + 0.5 * dt * k1);
  const VectorXd k3 = f(x + 0.5 * dt * k2);
  const VectorXd k4 = f(x + dt * k3);
  return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// ---------------------------------------------------------------------------------------------
// Kinematic tree
// ---------------------------------------------------------------------------------------------

/// Link i starts at the distal end of link kParent[i]; -1 is the rear foot tip.
/// The torso (2) and the front thigh (3) both hang on the hip, the distal end of link 1.
inline constexpr int kParent[kNumLinks] = {-1, 0, 1, 1, 3};

using Points = Eigen::Matrix<double, 2, kNumLinks>;

/// Proximal joint, distal tip and centre of mass of every link.
struct ChainPoints {
  Points proximal;
  Points distal;
  Points com;
};

/// Explicit walk over the tree from the rear foot tip at `base`.
inline ChainPoints chain_points(const BipedParams& prm, const Vec5& theta, const Vec2& base = Vec2::Zero()) {
  ChainPoints c;
  for (int i = 0; i < kNumLinks; ++i) {
    const Vec2 start = kParent[i] < 0 ? base : Vec2(c.distal.col(kParent[i]));
    const Vec2 u(std::sin(theta[i]), std::cos(theta[i]));
    c.proximal.col(i) = start;
    c.distal.col(i) = start + prm.l[i] * u;
    c.com.col(i) = start + prm.d[i] * u;
  }
  return c;
}

inline Vec2 hip(const BipedParams& prm, const Vec5& theta) {
  return chain_points(prm, theta).distal.col(kRearThigh);
}
inline Vec2 front_foot(const BipedParams& prm, const Vec5& theta) {
  return chain_points(prm, theta).distal.col(kFrontShank);
}
inline Vec2 body_com(const BipedParams& prm, const Vec5& theta) {
  return chain_points(prm, theta).com * prm.m / prm.m.sum();
}

/// Knee `knee` lies strictly ahead (+x) of the straight line from `from` to `to`,
/// evaluated at the knee's height.
inline bool ahead_of_line(const Vec2& knee, const Vec2& from, const Vec2& to) {
  const double s = (knee.y() - from.y()) / (to.y() - from.y());
  return knee.x() > from.x() + s * (to.x() - from.x());
}

// ---------------------------------------------------------------------------------------------
// Reference dynamics: pinned (q = theta) or floating (q = (x0, y0, theta)) chain
// ---------------------------------------------------------------------------------------------

/// Finite-difference steps of the reference (see the error budgets in the tests):
/// first derivatives of positions (|r| < 1.5 m, smooth): truncation h^2/6 |r'''| ~ 2e-11 and
/// round-off eps |r| / h ~ 2e-11 at h = 1e-5 (per unit speed).
inline constexpr double kPosStep = 1e-5;
/// Second directional derivatives (per unit |v|^2): truncation h^2/12 |r''''| ~ 1e-8 and
/// round-off 4 eps |r| / h^2 ~ 7e-9 at h = 3e-4.
inline constexpr double kAccStep = 3e-4;

class Chain {
public:
  Chain(const BipedParams& prm, bool floating) : prm_(prm), floating_(floating) {}

  int dofs() const { return floating_ ? kNumLinks + 2 : kNumLinks; }
  int offset() const { return floating_ ? 2 : 0; } ///< index of theta_1 in q
  Vec5 angles(const VectorXd& q) const { return q.segment<kNumLinks>(offset()); }
  Vec2 base(const VectorXd& q) const { return floating_ ? Vec2(q.head<2>()) : Vec2::Zero(); }

  /// Stacked link CoM positions (x_0, y_0, ..., x_4, y_4).
  VectorXd coms(const VectorXd& q) const {
    const Points c = chain_points(prm_, angles(q), base(q)).com;
    return Eigen::Map<const VectorXd>(c.data(), 2 * kNumLinks);
  }
  /// Rear foot tip followed by front foot tip (4 entries).
  VectorXd feet(const VectorXd& q) const {
    VectorXd f(4);
    f.head<2>() = base(q);
    f.tail<2>() = chain_points(prm_, angles(q), base(q)).distal.col(kFrontShank);
    return f;
  }

  double kinetic(const VectorXd& q, const VectorXd& qd) const {
    const VectorXd v = fd_directional([&](const VectorXd& x) { return coms(x); }, q, qd, kPosStep);
    double T = 0.0;
    for (int j = 0; j < kNumLinks; ++j) {
      const double w = qd[offset() + j];
      T += 0.5 * prm_.m[j] * v.segment<2>(2 * j).squaredNorm() + 0.5 * prm_.I[j] * w * w;
    }
    return T;
  }
  double potential(const VectorXd& q) const {
    const VectorXd c = coms(q);
    double V = 0.0;
    for (int j = 0; j < kNumLinks; ++j)
      V += prm_.m[j] * prm_.g * c[2 * j + 1];
    return V;
  }
  double energy(const VectorXd& q, const VectorXd& qd) const { return kinetic(q, qd) + potential(q); }

  /// Jacobian of the stacked CoMs (10 x dofs).
  MatrixXd com_jacobians(const VectorXd& q) const {
    return fd_jacobian([&](const VectorXd& x) { return coms(x); }, q, kPosStep);
  }
  /// sum_j m_j J_j^T J_j + sum_j I_j w_j w_j^T.
  MatrixXd mass(const VectorXd& q) const {
    const MatrixXd Jc = com_jacobians(q);
    MatrixXd M = MatrixXd::Zero(dofs(), dofs());
    for (int j = 0; j < kNumLinks; ++j) {
      const MatrixXd Jj = Jc.middleRows(2 * j, 2);
      M += prm_.m[j] * Jj.transpose() * Jj;
      M(offset() + j, offset() + j) += prm_.I[j];
    }
    return M;
  }
  /// Velocity part sum_j m_j J_j^T (Jdot_j q_dot) of the Newton-Euler equations.
  VectorXd velocity_forces(const VectorXd& q, const VectorXd& qd) const {
    const MatrixXd Jc = com_jacobians(q);
    const VectorXd a = fd_second_directional([&](const VectorXd& x) { return coms(x); }, q, qd, kAccStep);
    VectorXd f = VectorXd::Zero(dofs());
    for (int j = 0; j < kNumLinks; ++j)
      f += prm_.m[j] * Jc.middleRows(2 * j, 2).transpose() * a.segment<2>(2 * j);
    return f;
  }
  /// dV/dq by central differences.
  VectorXd gravity(const VectorXd& q) const {
    return fd_gradient([&](const VectorXd& x) { return potential(x); }, q, kPosStep);
  }

  const BipedParams& params() const { return prm_; }

private:
  BipedParams prm_;
  bool floating_;
};

/// Both feet fixed, floating reference: solves
///   [M  -A^T] [q_ddot]   [Q - velocity_forces - dV/dq]
///   [A   0  ] [Lambda] = [-Adot q_dot               ]
/// with the 4 constraints (rear foot, front foot) and Q = (0, 0, T).  Lambda = (F_rear, F_front),
/// the ground forces on the two foot tips.
struct FloatingSolution {
  VectorXd q_ddot; ///< (x0_ddot, y0_ddot, theta_ddot)
  Vec2 rear_force;
  Vec2 front_force;
};

inline FloatingSolution solve_floating_reference(const BipedParams& prm, const Vec5& theta,
                                                 const Vec5& theta_dot, const Vec5& T) {
  const Chain chain(prm, /*floating=*/true);
  const int n = chain.dofs();
  VectorXd q = VectorXd::Zero(n), qd = VectorXd::Zero(n), Q = VectorXd::Zero(n);
  q.tail<kNumLinks>() = theta;
  qd.tail<kNumLinks>() = theta_dot;
  Q.tail<kNumLinks>() = T; // joint torques do no work on a translation of the whole robot
  const auto feet = [&](const VectorXd& x) { return chain.feet(x); };
  const MatrixXd A = fd_jacobian(feet, q, kPosStep);
  const VectorXd Adot_qd = fd_second_directional(feet, q, qd, kAccStep);

  MatrixXd K = MatrixXd::Zero(n + 4, n + 4);
  K.topLeftCorner(n, n) = chain.mass(q);
  K.topRightCorner(n, 4) = -A.transpose();
  K.bottomLeftCorner(4, n) = A;
  VectorXd rhs(n + 4);
  rhs.head(n) = Q - chain.velocity_forces(q, qd) - chain.gravity(q);
  rhs.tail(4) = -Adot_qd;
  const VectorXd x = K.fullPivLu().solve(rhs);
  return {x.head(n), x.segment<2>(n), x.segment<2>(n + 2)};
}

// ---------------------------------------------------------------------------------------------
// Random states and parameter variants
// ---------------------------------------------------------------------------------------------

class Rng {
public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen_); }
  Vec5 uniform5(double a, double b) {
    Vec5 v;
    for (int i = 0; i < kNumLinks; ++i)
      v[i] = uniform(a, b);
    return v;
  }

private:
  std::mt19937_64 gen_;
};

/// Variant 0: Table 1.  Variant k > 0: Table 1 with relative errors drawn with seed k,
/// in [-0.4, 0.4] for m and I and in [-0.1, 0.1] for l and d.
inline constexpr int kNumVariants = 4;

inline BipedParams variant_params(int index) {
  const BipedParams nominal = table1_params();
  if (index == 0) return nominal;
  Rng rng(static_cast<std::uint64_t>(index));
  RelativeErrors E;
  E.m = rng.uniform5(-0.4, 0.4);
  E.I = rng.uniform5(-0.4, 0.4);
  E.l = rng.uniform5(-0.1, 0.1);
  E.d = rng.uniform5(-0.1, 0.1);
  return perturbed(nominal, E);
}

inline std::string variant_name(const ::testing::TestParamInfo<int>& info) {
  return info.param == 0 ? std::string("table1") : "perturbed" + std::to_string(info.param);
}

/// Samples p in the nominal-posture box until the IK succeeds with both knees clearly bent.
inline constexpr double kMinSampleKneeSine = 0.05;

struct DspState {
  Vec3 p, p_dot;
  Vec5 theta, theta_dot;
};

inline Vec3 random_posture(Rng& rng) {
  return Vec3(rng.uniform(0.28, 0.40), rng.uniform(0.44, 0.50), rng.uniform(-0.2, 0.2));
}

inline double min_knee_sine(const Vec5& theta) {
  return std::min(std::abs(std::sin(theta[0] - theta[1])), std::abs(std::sin(theta[3] - theta[4])));
}

inline DspState random_dsp_state(const BipedParams& prm, Rng& rng) {
  for (int attempt = 0; attempt < 10000; ++attempt) {
    DspState s;
    s.p = random_posture(rng);
    const InverseKinematics ik = inverse_kinematics(prm, s.p);
    if (ik.status != KinematicStatus::kOk || min_knee_sine(ik.theta) < kMinSampleKneeSine) continue;
    s.theta = ik.theta;
    s.p_dot = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3), rng.uniform(-1.0, 1.0));
    s.theta_dot = joint_velocity(task_jacobian(prm, s.theta), constraint_jacobian(prm, s.theta), s.p_dot);
    return s;
  }
  ADD_FAILURE() << "no DSP-feasible posture found";
  return {};
}

/// Unconstrained state: any angles, generic velocities.
struct FreeState {
  Vec5 theta, theta_dot;
};
inline FreeState random_free_state(Rng& rng) {
  return {rng.uniform5(-M_PI, M_PI), rng.uniform5(-2.0, 2.0)};
}

/// n states alternating between DSP-feasible (even k) and unconstrained (odd k).
inline std::vector<FreeState> mixed_states(const BipedParams& prm, Rng& rng, int n) {
  std::vector<FreeState> states;
  for (int k = 0; k < n; ++k) {
    if (k % 2 == 0) {
      const DspState s = random_dsp_state(prm, rng);
      states.push_back({s.theta, s.theta_dot});
    } else {
      states.push_back(random_free_state(rng));
    }
  }
  return states;
}

/// Fixture parameterised over the parameter variants; every test gets a fresh, fixed-seed Rng.
class VariantTest : public ::testing::TestWithParam<int> {
protected:
  void SetUp() override { ASSERT_EQ(validate(params), "") << "variant " << GetParam(); }
  std::vector<FreeState> mixed_states(int n) { return ref::mixed_states(params, rng, n); }

  const BipedParams params = variant_params(GetParam());
  const BipedModel model = make_model(params);
  Rng rng{0x5eed0000ULL + static_cast<std::uint64_t>(GetParam())};
};

inline VectorXd concat(const Vec5& a, const Vec5& b) {
  VectorXd x(2 * kNumLinks);
  x << a, b;
  return x;
}

} // namespace bipedmc::ref
