// Storage of one closed-loop DSP simulation (study + result) in an HDF5 file.
//
// Layout (SI units, rad).  Every dataset has a `units` string attribute (one entry per
// column, comma separated, when the columns differ, e.g. "m, m, rad"), a `description`,
// and, when it has named columns/elements, a `columns` string-array attribute (kLinkNames,
// kActuatorNames, kCoordNames, "x","y", or the quintic boundary names).  "1" = dimensionless.
//
//   /                    attributes tool="bipedmc", version, isa (io/build_attributes.hpp),
//                        study_name, study_text (the study file, UTF-8), study_path, L [m],
//                        g [m/s^2], status (string), status_code (int), message, mode, steps,
//                        rhs_evaluations, wall_time [s]
//   /params/true/{m,I,l,d}            5 each: the plant (result.true_params)
//   /params/estimate/{m,I,l,d}        5 each: the controller's model (result.estimate_params)
//   /params/relative_error/{m,I,l,d}  5 each: study.perturbation.errors (signed)
//   /controller/{Lambda,alpha,sigma,epsilon,nu} 3 each, eta 5 (result.controller, result.nu);
//                        attributes k_min, switching, alpha_from_epsilon (0/1), alpha_safety
//   /reference/{x_h,y_h,theta_3}      6 each: start, end, v_start, v_end, a_start, a_end;
//                        attribute duration [s]
//   /integrator          attributes stepper, abs_tol, rel_tol, dt_output [s], dt_fixed [s], max_steps
//   /initial/{p_error,p_dot_error}    3 each
//   /trajectory/t (N), theta, theta_dot, theta_ddot, T (N x 5), tau (N x 6),
//               p, p_dot, p_ref, p_dot_ref, e, s (N x 3), lambda, grf_rear, grf_front (N x 2),
//               mu_required (N; +inf where a normal force <= 0, see its `note` attribute)
//
// Each trajectory series must have N = result.t.size() rows and its column count (a
// series may be left empty, 0 x 0, only when N = 0); otherwise std::invalid_argument.
#pragma once

#include <string>

#include "config/campaign_study.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

class H5Group;

/// Writes the study and result to a temporary file beside `path`, syncs it and renames it onto
/// `path` (write_file_atomically, exec/atomic_file.hpp): on failure the temporary file is
/// removed, an existing `path` is left untouched and the exception (std::runtime_error naming
/// the file; OutputError when the file cannot be created, synced or renamed) is rethrown.
void write_simulation(const std::string& path, const CampaignStudy& study, const SimulationResult& result);

/// Writes the layout above into `root` (a file's root group or any other group).
void write_simulation(H5Group& root, const CampaignStudy& study, const SimulationResult& result);

/// The configuration groups every bipedmc file carries: /controller (with `controller`'s gains
/// and, when given, the nu of (20) used for alpha), /reference, /integrator and /initial.
void write_configuration(H5Group& root, const CampaignStudy& study, const ControllerConfig& controller,
                         const Vec3* nu);
/// /<parent>/<name>/{m, I, l, d} of a parameter set, with units.
void write_parameter_group(H5Group& parent, const char* name, const BipedParams& params,
                           const char* description);

} // namespace bipedmc
