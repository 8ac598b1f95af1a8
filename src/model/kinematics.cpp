#include "model/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace bipedmc {

Vec2 hip_position(const BipedParams& params, const Vec5& theta) {
  return params.l[kRearShank] * link_direction(theta[kRearShank]) +
         params.l[kRearThigh] * link_direction(theta[kRearThigh]);
}

Vec2 front_foot_position(const BipedParams& params, const Vec5& theta) {
  return hip_position(params, theta) + params.l[kFrontThigh] * link_direction(theta[kFrontThigh]) +
         params.l[kFrontShank] * link_direction(theta[kFrontShank]);
}

Eigen::Matrix<double, 2, 5> joint_positions(const BipedParams& params, const Vec5& theta) {
  Eigen::Matrix<double, 2, 5> out;
  const Vec2 knee_rear = params.l[kRearShank] * link_direction(theta[kRearShank]);
  const Vec2 hip = knee_rear + params.l[kRearThigh] * link_direction(theta[kRearThigh]);
  const Vec2 knee_front = hip + params.l[kFrontThigh] * link_direction(theta[kFrontThigh]);
  out.col(0) = knee_rear;
  out.col(1) = hip;
  out.col(2) = hip + params.l[kTorso] * link_direction(theta[kTorso]);
  out.col(3) = knee_front;
  out.col(4) = knee_front + params.l[kFrontShank] * link_direction(theta[kFrontShank]);
  return out;
}

Eigen::Matrix<double, 2, 5> link_com_positions(const BipedParams& params, const Vec5& theta) {
  Eigen::Matrix<double, 2, 5> com;
  Vec2 base = Vec2::Zero(); // proximal joint of the current link
  for (int i = 0; i < kNumLinks; ++i) {
    const Vec2 u = link_direction(theta[i]);
    com.col(i) = base + params.d[i] * u;
    base += kChain[i] * params.l[i] * u; // the torso tip carries nothing
  }
  return com;
}

Vec2 com_position(const BipedParams& params, const Vec5& theta) {
  return link_com_positions(params, theta) * params.m / params.m.sum();
}

Vec3 task_coordinates(const BipedParams& params, const Vec5& theta) {
  const Vec2 hip = hip_position(params, theta);
  return Vec3(hip.x(), hip.y(), theta[kTorso]);
}

Vec2 constraint_residual(const BipedParams& params, const Vec5& theta) {
  return front_foot_position(params, theta) - Vec2(params.L, 0.0);
}

LinkTrig link_trig(const Vec5& theta) {
  LinkTrig t;
  for (int i = 0; i < kNumLinks; ++i) {
    t.s[i] = std::sin(theta[i]);
    t.c[i] = std::cos(theta[i]);
  }
  return t;
}

Mat35 task_jacobian(const BipedParams& params, const LinkTrig& trig) {
  Mat35 R = Mat35::Zero();
  for (int i : {kRearShank, kRearThigh}) {
    R(kHipX, i) = params.l[i] * trig.c[i];
    R(kHipY, i) = -params.l[i] * trig.s[i];
  }
  R(kTrunk, kTorso) = 1.0;
  return R;
}

Mat35 task_jacobian_dot(const BipedParams& params, const LinkTrig& trig, const Vec5& theta_dot) {
  Mat35 Rd = Mat35::Zero();
  for (int i : {kRearShank, kRearThigh}) {
    Rd(kHipX, i) = -params.l[i] * trig.s[i] * theta_dot[i];
    Rd(kHipY, i) = -params.l[i] * trig.c[i] * theta_dot[i];
  }
  return Rd;
}

Mat25 constraint_jacobian(const BipedParams& params, const LinkTrig& trig) {
  Mat25 J;
  for (int i = 0; i < kNumLinks; ++i) {
    J(0, i) = kChain[i] * params.l[i] * trig.c[i];
    J(1, i) = -kChain[i] * params.l[i] * trig.s[i];
  }
  return J;
}

Mat25 constraint_jacobian_dot(const BipedParams& params, const LinkTrig& trig, const Vec5& theta_dot) {
  Mat25 Jd;
  for (int i = 0; i < kNumLinks; ++i) {
    Jd(0, i) = -kChain[i] * params.l[i] * trig.s[i] * theta_dot[i];
    Jd(1, i) = -kChain[i] * params.l[i] * trig.c[i] * theta_dot[i];
  }
  return Jd;
}

Mat35 task_jacobian(const BipedParams& params, const Vec5& theta) {
  return task_jacobian(params, link_trig(theta));
}

Mat35 task_jacobian_dot(const BipedParams& params, const Vec5& theta, const Vec5& theta_dot) {
  return task_jacobian_dot(params, link_trig(theta), theta_dot);
}

Mat25 constraint_jacobian(const BipedParams& params, const Vec5& theta) {
  return constraint_jacobian(params, link_trig(theta));
}

Mat25 constraint_jacobian_dot(const BipedParams& params, const Vec5& theta, const Vec5& theta_dot) {
  return constraint_jacobian_dot(params, link_trig(theta), theta_dot);
}

Mat5 stacked_jacobian(const Mat35& R, const Mat25& J) {
  Mat5 W;
  W.topRows<3>() = R;
  W.bottomRows<2>() = J;
  return W;
}

const char* to_string(KinematicStatus status) {
  switch (status) {
  case KinematicStatus::kOk: return "ok";
  case KinematicStatus::kRearLegUnreachable: return "rear leg cannot reach the hip";
  case KinematicStatus::kFrontLegUnreachable: return "front leg cannot reach the front foot";
  case KinematicStatus::kSingular: return "straight knee: [R; J] loses rank";
  }
  return "unknown";
}

namespace {

/// Absolute angle of a vector v measured from the upward vertical towards +x,
/// on the branch centred on `centre` (0 for links pointing up, pi for links pointing down).
double vector_angle(const Vec2& v, double centre) {
  // atan2(sin, cos) with u = (sin, cos) gives the angle in (-pi, pi]; shift the cut
  // to the side opposite to `centre` so that legs pointing down stay continuous.
  const double a = std::atan2(v.x(), v.y());
  if (centre > 0.0 && a < 0.0) return a + 2.0 * M_PI;
  return a;
}

} // namespace

InverseKinematics inverse_kinematics(const BipedParams& params, const Vec3& p) {
  InverseKinematics ik;
  const double l1 = params.l[kRearShank], l2 = params.l[kRearThigh];
  const double l4 = params.l[kFrontThigh], l5 = params.l[kFrontShank];
  const Vec2 hip(p[kHipX], p[kHipY]);
  const Vec2 foot(params.L, 0.0);

  // Rear leg: ankle at the origin, hip at `hip`.  Law of cosines for the ankle angle.
  const double r = hip.norm();
  ik.rear_reach = r / (l1 + l2);
  if (!(r < l1 + l2) || !(r > std::abs(l1 - l2))) {
    ik.status = KinematicStatus::kRearLegUnreachable;
    return ik;
  }
  const double beta = std::acos(std::clamp((l1 * l1 + r * r - l2 * l2) / (2.0 * l1 * r), -1.0, 1.0));
  // Knee ahead of the ankle-hip line: rotate the ankle->hip direction towards +x.
  ik.theta[kRearShank] = vector_angle(hip, 0.0) + beta;
  const Vec2 knee_rear = l1 * link_direction(ik.theta[kRearShank]);
  ik.theta[kRearThigh] = vector_angle(hip - knee_rear, 0.0);

  // Front leg: hip to foot.  The thigh points down, so its angle lives near pi;
  // rotating towards +x from downwards means decreasing theta.
  const Vec2 v = foot - hip;
  const double q = v.norm();
  ik.front_reach = q / (l4 + l5);
  if (!(q < l4 + l5) || !(q > std::abs(l4 - l5))) {
    ik.status = KinematicStatus::kFrontLegUnreachable;
    return ik;
  }
  const double gamma = std::acos(std::clamp((l4 * l4 + q * q - l5 * l5) / (2.0 * l4 * q), -1.0, 1.0));
  ik.theta[kFrontThigh] = vector_angle(v, M_PI) - gamma;
  const Vec2 knee_front = hip + l4 * link_direction(ik.theta[kFrontThigh]);
  ik.theta[kFrontShank] = vector_angle(foot - knee_front, M_PI);
  ik.theta[kTorso] = p[kTrunk];

  const double s_rear = std::sin(ik.theta[kRearShank] - ik.theta[kRearThigh]);
  const double s_front = std::sin(ik.theta[kFrontThigh] - ik.theta[kFrontShank]);
  if (std::abs(s_rear) < kMinKneeSine || std::abs(s_front) < kMinKneeSine) {
    ik.status = KinematicStatus::kSingular;
  }
  return ik;
}

} // namespace bipedmc
