// Immutable model: physical parameters plus the constants of (A1)-(A3) derived from them.
#pragma once

#include "model/biped_params.hpp"

namespace bipedmc {

/// a_i of the Appendix: 1 when link i carries the chain on (its distal joint is the
/// proximal joint of a later link), 0 for the torso, whose tip carries nothing.
inline constexpr double kChain[kNumLinks] = {1.0, 1.0, 0.0, 1.0, 1.0};

/// Parameters plus the inertial terms p_ij and g_i of the Appendix.  Built once per
/// parameter set and shared read-only by every evaluation (thread safe).
struct BipedModel {
  BipedParams params;
  Mat5 P = Mat5::Zero();  ///< p_ij of (A1)-(A2), symmetric [kg m^2]
  Vec5 gc = Vec5::Zero(); ///< g_i of (A3) [N m]: G_i = -g_i sin(theta_i), see src/model/README.md
};

/// Computes p_ij and g_i from the parameters (Appendix of the paper).
BipedModel make_model(const BipedParams& params);

} // namespace bipedmc
