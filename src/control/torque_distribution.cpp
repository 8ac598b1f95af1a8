#include "control/torque_distribution.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "control/sliding_mode_controller.hpp"
#include "model/contact.hpp"

namespace bipedmc {

Mat5 actuated_to_generalized() {
  // Columns: the generalized torque each actuated joint produces (T = A^T tau, actuation.hpp).
  Mat5 P = Mat5::Zero();
  enum : int { kRk = 0, kRh = 1, kFh = 2, kFk = 3, kFa = 4 }; // columns of tau_a
  P(kRearShank, kRk) = 1.0;
  P(kRearThigh, kRk) = -1.0;
  P(kRearThigh, kRh) = 1.0;
  P(kTorso, kRh) = -1.0;
  P(kTorso, kFh) = -1.0;
  P(kFrontThigh, kFh) = 1.0;
  P(kFrontThigh, kFk) = -1.0;
  P(kFrontShank, kFk) = 1.0;
  P(kFrontShank, kFa) = -1.0;
  return P;
}

FrontForceMap front_force_map(const ReducedDynamics& rd, const Vec3& p_dot) {
  FrontForceMap m;
  m.G = rd.Sc2_llt.solve(rd.Sb2);
  m.lambda_0 = -rd.Sc2_llt.solve(rd.Sa21 * p_dot - rd.Sb2 * rd.h);
  return m;
}

Vec2 total_ground_force(const BipedModel& model, const ReducedDynamics& rd, const Vec5& theta,
                        const Vec5& theta_dot, const Vec3& p_ddot) {
  const Vec5 theta_ddot = joint_acceleration(rd, theta_dot, p_ddot);
  const Vec2 a_com = com_acceleration(model, theta, theta_dot, theta_ddot);
  return model.params.total_mass() * (a_com + Vec2(0.0, model.params.g));
}

namespace {

/// Least ||tau_a|| subject to E T = f with T = P tau_a: the minimum-norm solution
/// tau_a = (E P)^T ((E P)(E P)^T)^-1 f of an underdetermined system (K < 5 rows, full row
/// rank), or the unique solution when K = 5.
template <int K>
Vec5 least_actuator_torque(const Mat5& P, const Eigen::Matrix<double, K, 5>& E,
                           const Eigen::Matrix<double, K, 1>& f) {
  const Eigen::Matrix<double, K, 5> EP = E * P;
  if constexpr (K == 5) {
    return P * EP.partialPivLu().solve(f);
  } else {
    const Eigen::Matrix<double, K, K> gram = EP * EP.transpose(); // SPD for full row rank
    return P * (EP.transpose() * gram.llt().solve(f));
  }
}

} // namespace

Vec5 distribute_torque(TorqueDistribution distribution, double min_load_share, const BipedModel& model,
                       const ReducedDynamics& rd, const Vec5& theta, const Vec5& theta_dot, const Vec3& p_dot,
                       const Vec3& p_ddot_cmd, DistributionInfo* info) {
  const Vec2 F = total_ground_force(model, rd, theta, theta_dot, p_ddot_cmd);
  return distribute_torque(distribution, min_load_share, rd.C, rd.h, Vec3(rd.B * p_dot), p_ddot_cmd, F,
                           front_force_map(rd, p_dot), info);
}

Vec5 distribute_torque(TorqueDistribution distribution, double min_load_share, const Mat35& C, const Vec5& h,
                       const Vec3& B_p_dot, const Vec3& p_ddot_cmd, const Vec2& F, const FrontForceMap& front,
                       DistributionInfo* info) {
  // Motion rows (13): C T = C H + p_ddot_cmd - B p_dot.
  const Vec3 f_motion = C * h + p_ddot_cmd - B_p_dot;

  auto record = [&](const Vec5& T, bool clamped) {
    if (info != nullptr) {
      info->F_total = F;
      info->lambda = front.lambda_0 - front.G * T;
      info->load_share = F.y() > 0.0 ? info->lambda.y() / F.y() : 0.0;
      info->share_clamped = clamped;
    }
    return T;
  };
  if (distribution == TorqueDistribution::kPseudoInverse || !(F.y() > 0.0))
    return record(Vec5(h + pseudo_inverse_apply(C, p_ddot_cmd - B_p_dot)), false);

  const Mat5 P = actuated_to_generalized();
  const double lo = min_load_share, hi = 1.0 - min_load_share;
  auto share_of = [&](const Vec5& T) { return (front.lambda_0.y() - front.G.row(1).dot(T)) / F.y(); };

  if (distribution == TorqueDistribution::kMinActuatorTorque) {
    const Vec5 T = least_actuator_torque<3>(P, C, f_motion);
    const double share = share_of(T);
    if (share >= lo && share <= hi) return record(T, false);
    // The one violated bound becomes active (a slab constraint on a convex QP): lambda_y = share F_y.
    const double target = share < lo ? lo : hi;
    Eigen::Matrix<double, 4, 5> E;
    Eigen::Matrix<double, 4, 1> f;
    E.topRows<3>() = C;
    f.head<3>() = f_motion;
    E.row(3) = front.G.row(1);
    f[3] = front.lambda_0.y() - target * F.y();
    return record(least_actuator_torque<4>(P, E, f), true);
  }

  // Friction-optimal: lambda parallel to F, lambda_x F_y - lambda_y F_x = 0, linear in T.
  Eigen::Matrix<double, 4, 5> E;
  Eigen::Matrix<double, 4, 1> f;
  E.topRows<3>() = C;
  f.head<3>() = f_motion;
  E.row(3) = F.y() * front.G.row(0) - F.x() * front.G.row(1);
  f[3] = F.y() * front.lambda_0.x() - F.x() * front.lambda_0.y();
  const Vec5 T = least_actuator_torque<4>(P, E, f);
  const double share = share_of(T);
  if (share >= lo && share <= hi) return record(T, false);
  // On the parallel line the share is the only freedom left: fix lambda = share F.
  const double target = share < lo ? lo : hi;
  Mat5 E5;
  Vec5 f5;
  E5.topRows<3>() = C;
  f5.head<3>() = f_motion;
  E5.bottomRows<2>() = front.G;
  f5.tail<2>() = front.lambda_0 - target * F;
  return record(least_actuator_torque<5>(P, E5, f5), true);
}

} // namespace bipedmc
