#include "model/constrained_dynamics.hpp"

#include "model/dynamics.hpp"
#include "model/kinematics.hpp"

namespace bipedmc {

namespace {

/// Solves [R; J] x = b for the DSP's structure (src/model/README.md): R's rows are
/// (A | 0 | 0) for the hip and e_3 for the trunk, J = (A' | 0 | F) with the rear leg's 2x2
/// block A' and the front leg's F, so x_12 = A^-1 b_12, x_3 = b_3, x_45 = F^-1 (b_45 - A' x_12).
/// Two 2x2 solves by Cramer's rule instead of a pivoted 5x5 LU; both blocks are regular away
/// from a straight knee, which inverse_kinematics rejects.
template <int Cols>
Eigen::Matrix<double, 5, Cols> solve_stacked(const Mat35& R, const Mat25& J,
                                             const Eigen::Matrix<double, 5, Cols>& b) {
  const auto solve2 = [](double a, double c, double d, double e, const auto& rhs) {
    // [a c; d e] y = rhs
    const double det = a * e - c * d;
    Eigen::Matrix<double, 2, Cols> y;
    y.row(0) = (e * rhs.row(0) - c * rhs.row(1)) / det;
    y.row(1) = (a * rhs.row(1) - d * rhs.row(0)) / det;
    return y;
  };
  Eigen::Matrix<double, 5, Cols> x;
  x.template topRows<2>() = solve2(R(0, 0), R(0, 1), R(1, 0), R(1, 1), b.template topRows<2>());
  x.row(2) = b.row(2);
  const Eigen::Matrix<double, 2, Cols> rest =
      b.template bottomRows<2>() - J.leftCols<2>() * x.template topRows<2>();
  x.template bottomRows<2>() = solve2(J(0, 3), J(0, 4), J(1, 3), J(1, 4), rest);
  return x;
}

} // namespace

void evaluate_reduced_dynamics(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot,
                               ReducedDynamics& out) {
  const BipedParams& prm = model.params;
  const LinkTrig trig = link_trig(theta); // the only trigonometry of the evaluation
  out.D = mass_matrix(model, trig);
  out.h = bias_forces(model, trig, theta_dot);
  out.R = task_jacobian(prm, trig);
  out.J = constraint_jacobian(prm, trig);
  out.Rdot = task_jacobian_dot(prm, trig, theta_dot);
  out.Jdot = constraint_jacobian_dot(prm, trig, theta_dot);

  // S_a = Wdot W^-1 with W = [R; J]; only its first three columns multiply [p_dot; 0].
  // X = W^-1 [I_3; 0], by the block structure of W (not symmetric, but block triangular).
  const Mat5 W = stacked_jacobian(out.R, out.J);
  Eigen::Matrix<double, 5, 3> E3 = Eigen::Matrix<double, 5, 3>::Zero();
  E3.topRows<3>().setIdentity();
  const Eigen::Matrix<double, 5, 3> X = solve_stacked<3>(out.R, out.J, E3);
  out.Sa11 = out.Rdot * X;
  out.Sa21 = out.Jdot * X;

  // S_b = W D^-1 and S_c = W D^-1 J^T through one Cholesky factorisation of D.
  out.D_llt.compute(out.D);
  const Mat5 Dinv_Wt = out.D_llt.solve(W.transpose()); // D^-1 W^T, columns: R^T | J^T
  out.Sb1 = Dinv_Wt.leftCols<3>().transpose();         // R D^-1 (D symmetric)
  out.Sb2 = Dinv_Wt.rightCols<2>().transpose();        // J D^-1
  out.Sc1 = out.R * Dinv_Wt.rightCols<2>();
  out.Sc2 = out.J * Dinv_Wt.rightCols<2>();
  out.Sc2_llt.compute(out.Sc2);

  // (13): eliminate lambda with (12b).
  out.B = out.Sa11 - out.Sc1 * out.Sc2_llt.solve(out.Sa21);
  out.C = out.Sb1 - out.Sc1 * out.Sc2_llt.solve(out.Sb2);
}

Vec3 reduced_acceleration(const ReducedDynamics& rd, const Vec3& p_dot, const Vec5& T) {
  return rd.B * p_dot + rd.C * (T - rd.h);
}

Vec2 constraint_force(const ReducedDynamics& rd, const Vec3& p_dot, const Vec5& T) {
  return -rd.Sc2_llt.solve(rd.Sa21 * p_dot + rd.Sb2 * (T - rd.h));
}

Vec5 joint_acceleration(const ReducedDynamics& rd, const Vec5& theta_dot, const Vec3& p_ddot) {
  Vec5 rhs;
  rhs.head<3>() = p_ddot - rd.Rdot * theta_dot;
  rhs.tail<2>() = -rd.Jdot * theta_dot;
  return solve_stacked<1>(rd.R, rd.J, rhs);
}

Vec5 joint_velocity(const Mat35& R, const Mat25& J, const Vec3& p_dot) {
  Vec5 rhs;
  rhs.head<3>() = p_dot;
  rhs.tail<2>().setZero();
  return solve_stacked<1>(R, J, rhs);
}

KktSolution solve_kkt(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot, const Vec5& T) {
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  const Mat25 J = constraint_jacobian(model.params, theta);
  const Mat25 Jdot = constraint_jacobian_dot(model.params, theta, theta_dot);
  Mat7 K = Mat7::Zero();
  K.topLeftCorner<5, 5>() = mass_matrix(model, theta);
  K.topRightCorner<5, 2>() = -J.transpose();
  K.bottomLeftCorner<2, 5>() = J;
  Vec7 rhs;
  rhs.head<5>() = T - bias_forces(model, theta, theta_dot);
  rhs.tail<2>() = -Jdot * theta_dot;
  const Vec7 x = K.fullPivLu().solve(rhs);
  return {x.head<5>(), x.tail<2>()};
}

} // namespace bipedmc
