#include "sim/fused_model.hpp"

namespace bipedmc {

namespace {

/// Relative width of the band around each reachability test of the algebraic inverse
/// kinematics within which the reference inverse_kinematics decides (fused_model.hpp): the two
/// compute r, q and the knee sines with different roundings (a few ulp), far below 1e-9.
constexpr double kReachMargin = 1e-9;

} // namespace

Vec3 max_nu_along_reference_fused(const BipedModel& estimate, const ControllerConfig& config,
                                  const DspReference& reference, int n_points, Reach reach, int* referred) {
  const fused::ModelSide m = fused::side_of(estimate);
  const double L = estimate.params.L;
  Vec3 nu_max = Vec3::Zero();
  ReducedDynamics rd; // the reference's workspace, for the points it decides
  fused::Trig tr;
  Mat35 C;
  Vec3 nu;
  if (referred != nullptr) *referred = 0;
  for (int k = 0; k < n_points; ++k) {
    const double t = reference.duration() * k / (n_points - 1);
    const ReferencePoint r = reference.at(t);
    // C_hat of (13) at the estimate's configuration for p_d(t): the angles alone (nu of (20)
    // needs no theta_dot).
    if (fused::algebraic_ik(m.l, L, r.p, tr, kReachMargin) && fused::task_space_input_matrix(m, tr, C)) {
      nu = sliding_condition_nu(C, config);
      if (nu.allFinite()) {
        nu_max = nu_max.cwiseMax(nu);
        continue;
      }
    }
    if (referred != nullptr) ++*referred;
    if (nu_at_reference_point(estimate, config, r, t, reach, rd, nu)) nu_max = nu_max.cwiseMax(nu);
  }
  return nu_max;
}

} // namespace bipedmc
