// The sliding condition (20) and the choice of alpha through (21); derivation in src/control/README.md.
#pragma once

#include <stdexcept>

#include "base/errors.hpp"
#include "control/controller_config.hpp"
#include "model/biped_model.hpp"
#include "model/constrained_dynamics.hpp"
#include "reference/dsp_reference.hpp"

namespace bipedmc {

/// nu_i of (20) for one C_hat:  nu_i = (|C_hat| eta)_i / (K_min ((|C_hat| eta)_i + sigma_i)).
Vec3 sliding_condition_nu(const Mat35& C_hat, const ControllerConfig& config);

/// Largest nu_i of (20) along the reference (n_points uniform times over the DSP), with
/// C_hat of the estimated model at the reference configuration (theta from its inverse
/// kinematics, theta_dot from p_dot_d).  With `Reach::kRequired` (alpha designed from nu,
/// (21)) a reference point the estimated model cannot reach throws DesignError; with
/// `Reach::kSkipUnreachable` (alpha given: nu is a diagnostic only) such points are left out
/// of the max (nu = 0 if none is reachable), since the controller never needs the estimated
/// model's inverse kinematics -- it evaluates C_hat at the measured configuration.
enum class Reach { kRequired, kSkipUnreachable };
Vec3 max_nu_along_reference(const BipedModel& estimate, const ControllerConfig& config,
                            const DspReference& reference, int n_points = 101,
                            Reach reach = Reach::kRequired);

/// nu of (20) at one reference point r (at time t) by the reference path: the estimated
/// model's inverse_kinematics, theta_dot from p_dot_d and C_hat of evaluate_reduced_dynamics
/// (`rd` its workspace).  False when r is not reachable and `reach` is Reach::kSkipUnreachable;
/// with Reach::kRequired that throws DesignError kUnreachable.  The step of
/// max_nu_along_reference, shared with the fused design (sim/fused_model.hpp).
bool nu_at_reference_point(const BipedModel& estimate, const ControllerConfig& config,
                           const ReferencePoint& r, double t, Reach reach, ReducedDynamics& rd, Vec3& nu);

/// alpha_i = safety / (2 eps_i) ln((1 + nu_i) / (1 - nu_i)), (21).  Throws DesignError when
/// some nu_i >= 1: then no alpha satisfies (20) and sigma (or K_min) must grow.
Vec3 alpha_from_nu(const Vec3& nu, const Vec3& epsilon, double safety);

class DesignError : public RefusalError {
public:
  enum class Kind {
    kUnreachable, ///< the estimated model cannot reach the reference
    kInfeasible,  ///< some nu_i >= 1: no alpha satisfies (20)
  };
  DesignError(Kind kind, const std::string& what) : RefusalError(what), kind_(kind) {}
  Kind kind() const { return kind_; }

private:
  Kind kind_;
};

} // namespace bipedmc
