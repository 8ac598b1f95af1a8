// Physical parameters of the five-link biped and the paper's Table 1.
#pragma once

#include <array>
#include <string>

#include "base/describe.hpp"
#include "base/types.hpp"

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

/// Returns an empty string when the parameters describe a physical robot,
/// otherwise a message naming the first offending parameter (e.g. "m[2] <= 0").
std::string validate(const BipedParams& params);

/// [robot] of a study file (every key optional: Table 1 values are kept).
template <class Archive> void describe(Archive& a, BipedParams& robot) {
  a.field("m", robot.m, {"kg", "link masses", range::closed(1e-3, 1e3)});
  a.field("I", robot.I, {"kg m^2", "link inertias about their centre of mass", range::closed(1e-6, 1e2)});
  a.field("l", robot.l, {"m", "link lengths", range::closed(1e-2, 5.0)});
  a.field("d", robot.d,
          {"m", "centre-of-mass offset from the link's proximal joint, <= l", range::closed(0.0, 5.0)});
  a.field("g", robot.g, {"m/s^2", "gravitational acceleration", range::closed(0.1, 100.0)});
  a.field("L", robot.L, {"m", "step length: front foot tip at (L, 0)", range::closed(1e-2, 5.0)});
  a.check("d_i <= l_i for every link, then the robot is physical (validate)", [&robot]() -> Problem {
    for (int i = 0; i < kNumLinks; ++i) {
      if (robot.d[i] > robot.l[i])
        return {"d", element_label(i, kNumLinks) + "must be <= l = " + format_number(robot.l[i]) + ", got " +
                         format_number(robot.d[i])};
    }
    return {"", validate(robot)};
  });
}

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

/// Names of the link indices, for messages and HDF5 attributes.
inline constexpr std::array<const char*, kNumLinks> kLinkNames = {"rear_shank", "rear_thigh", "torso",
                                                                  "front_thigh", "front_shank"};
inline constexpr std::array<const char*, kNumActuators> kActuatorNames = {
    "rear_ankle", "rear_knee", "rear_hip", "front_hip", "front_knee", "front_ankle"};
inline constexpr std::array<const char*, kNumCoords> kCoordNames = {"x_h", "y_h", "theta_3"};

} // namespace bipedmc
