#include "model/actuation.hpp"

namespace bipedmc {

Vec5 generalized_from_actuator(const Vec6& tau) {
  Vec5 T;
  T[kRearShank] = -tau[kRearAnkle] + tau[kRearKnee];
  T[kRearThigh] = -tau[kRearKnee] + tau[kRearHip];
  T[kTorso] = -tau[kRearHip] - tau[kFrontHip];
  T[kFrontThigh] = tau[kFrontHip] - tau[kFrontKnee];
  T[kFrontShank] = tau[kFrontKnee] - tau[kFrontAnkle];
  return T;
}

Vec6 joint_rates(const Vec5& theta_dot) {
  const Vec5& w = theta_dot;
  Vec6 q_dot;
  q_dot[kRearAnkle] = -w[kRearShank];
  q_dot[kRearKnee] = w[kRearShank] - w[kRearThigh];
  q_dot[kRearHip] = w[kRearThigh] - w[kTorso];
  q_dot[kFrontHip] = w[kFrontThigh] - w[kTorso];
  q_dot[kFrontKnee] = w[kFrontShank] - w[kFrontThigh];
  q_dot[kFrontAnkle] = -w[kFrontShank];
  return q_dot;
}

Vec6 actuator_from_generalized(const Vec5& T) {
  Vec6 tau;
  tau[kRearAnkle] = 0.0; // passive
  tau[kRearKnee] = T[kRearShank];
  tau[kRearHip] = T[kRearShank] + T[kRearThigh];
  tau[kFrontHip] = -(T[kRearShank] + T[kRearThigh] + T[kTorso]);
  tau[kFrontKnee] = tau[kFrontHip] - T[kFrontThigh];
  tau[kFrontAnkle] = tau[kFrontKnee] - T[kFrontShank];
  return tau;
}

} // namespace bipedmc
