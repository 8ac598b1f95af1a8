// Physical parameters of the five-link biped and the paper's Table 1.
#pragma once

#include <array>
#include <string>

#include "model/types.hpp"

namespace bipedmc {

/// Immutable physical parameters of one biped.  Every link keeps its own values,
/// indexed by `Link`.  d_i is measured from link i's proximal joint in chain order
/// (joint i of the paper), along the link.
struct BipedParams {
  Vec5 m = Vec5::Zero(); ///< link masses [kg]
  Vec5 I = Vec5::Zero(); ///< link inertias about their centre of mass [kg m^2]
  Vec5 l = Vec5::Zero(); ///< link lengths [m]
  Vec5 d = Vec5::Zero(); ///< centre-of-mass offset from joint i [m]
  double g = 9.81;       ///< gravitational acceleration [m/s^2]
  double L = 0.68;       ///< step length: front foot tip at (L, 0) [m]

  double total_mass() const { return m.sum(); }
};

/// The nominal robot of Table 1 (Hurmuzlu's biped).  Table 1 lists d from the
/// lower joint of each link (Hurmuzlu's convention).  Both legs are physically
/// identical, so in the paper's chain convention the rear leg keeps the table's
/// d while the front leg, traversed from the hip down, has d = l - d_table.
BipedParams table1_params();

/// Relative parameter errors E (dimensionless), one value per link and group.
/// A parameter phi becomes (1 + E) phi, the paper's phi_hat = (1 + E) phi.
struct RelativeErrors {
  Vec5 m = Vec5::Zero();
  Vec5 I = Vec5::Zero();
  Vec5 l = Vec5::Zero();
  Vec5 d = Vec5::Zero();
};

/// phi -> (1 + E) phi for every parameter; g and L are unchanged.
BipedParams perturbed(const BipedParams& nominal, const RelativeErrors& E);

/// Returns an empty string when the parameters describe a physical robot,
/// otherwise a message naming the first offending parameter (e.g. "m[2] <= 0").
std::string validate(const BipedParams& params);

/// Names of the link indices, for messages and HDF5 attributes.
inline constexpr std::array<const char*, kNumLinks> kLinkNames = {"rear_shank", "rear_thigh", "torso",
                                                                  "front_thigh", "front_shank"};
inline constexpr std::array<const char*, kNumActuators> kActuatorNames = {
    "rear_ankle", "rear_knee", "rear_hip", "front_hip", "front_knee", "front_ankle"};
inline constexpr std::array<const char*, kNumCoords> kCoordNames = {"x_h", "y_h", "theta_3"};

} // namespace bipedmc
