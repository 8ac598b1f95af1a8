// Fixed-size Eigen types and named indices used everywhere in bipedmc.
//
// Conventions (written once, used everywhere; see src/model/README.md):
//  * SI units: m, kg, s, N, N m, rad.
//  * World frame: x forward (walking direction), y up, origin at the rear foot tip.
//  * Absolute link angle theta_i is measured from the upward vertical towards +x,
//    so a link of length l whose proximal joint is at the origin ends at
//    (l sin theta, l cos theta), eq. (3) of the paper.
#pragma once

#include <Eigen/Core>

namespace bipedmc {

inline constexpr int kNumLinks = 5;       ///< links of the biped
inline constexpr int kNumCoords = 3;      ///< independent DSP coordinates p
inline constexpr int kNumConstraints = 2; ///< holonomic constraints (1)
inline constexpr int kNumActuators = 6;   ///< joint actuators incl. passive rear ankle
inline constexpr int kNumParams = 20;     ///< m, I, l, d for each of the 5 links

/// Links in chain order from the rear (supporting) foot tip.  Link i's
/// proximal joint is "joint i" of the paper (rear ankle, rear knee, hip, hip, front knee).
enum Link : int {
  kRearShank = 0,  ///< paper link 1, from the rear ankle to the rear knee
  kRearThigh = 1,  ///< paper link 2, from the rear knee to the hip
  kTorso = 2,      ///< paper link 3, from the hip upwards
  kFrontThigh = 3, ///< paper link 4, from the hip to the front knee
  kFrontShank = 4, ///< paper link 5, from the front knee to the front foot tip
};

/// Independent generalized coordinates p = (x_h, y_h, theta_3) of the DSP.
enum Coord : int { kHipX = 0, kHipY = 1, kTrunk = 2 };

/// Actuated joints.  tau_j is conjugate to the anatomical joint angle q_j
/// (distal link minus proximal link, torso is the root); see src/model/README.md.
enum Actuator : int {
  kRearAnkle = 0, ///< passive in the DSP: always zero
  kRearKnee = 1,
  kRearHip = 2,
  kFrontHip = 3,
  kFrontKnee = 4,
  kFrontAnkle = 5,
};

/// Parameter groups of the uncertainty model.
enum ParamGroup : int { kMass = 0, kInertia = 1, kLength = 2, kComOffset = 3 };

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat2 = Eigen::Matrix<double, 2, 2>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat25 = Eigen::Matrix<double, 2, 5>;
using Mat35 = Eigen::Matrix<double, 3, 5>;
using Mat53 = Eigen::Matrix<double, 5, 3>;
using Mat52 = Eigen::Matrix<double, 5, 2>;
using Mat2x5 = Mat25;

} // namespace bipedmc
