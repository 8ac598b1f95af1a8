#include "io/simulation_writer.hpp"

#include <array>
#include <initializer_list>
#include <stdexcept>
#include <vector>

#include "exec/atomic_file.hpp"
#include "io/build_attributes.hpp"
#include "io/hdf5_attribute_archive.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {

namespace {

/// Names of the columns (2-D datasets) or elements (small 1-D datasets).
enum class Columns { kNone, kLinks, kActuators, kCoords, kPlanar, kQuintic };

std::vector<std::string> column_names(Columns columns) {
  switch (columns) {
  case Columns::kLinks: return {kLinkNames.begin(), kLinkNames.end()};
  case Columns::kActuators: return {kActuatorNames.begin(), kActuatorNames.end()};
  case Columns::kCoords: return {kCoordNames.begin(), kCoordNames.end()};
  case Columns::kPlanar: return {"x", "y"};
  case Columns::kQuintic: return {"start", "end", "v_start", "v_end", "a_start", "a_end"};
  case Columns::kNone: break;
  }
  return {};
}

/// Columns of a trajectory series, elements of a small vector (1 for kNone).
Eigen::Index column_count(Columns columns) {
  return columns == Columns::kNone ? 1 : static_cast<Eigen::Index>(column_names(columns).size());
}

void annotate(H5Dataset& dataset, const char* units, Columns columns, const char* description) {
  dataset.write_string_attribute("units", units);
  if (columns != Columns::kNone) dataset.write_strings_attribute("columns", column_names(columns));
  if (description != nullptr) dataset.write_string_attribute("description", description);
}

// ---------------------------------------------------------------------------------------
// Small vectors (parameters, gains, boundary data)

struct VectorEntry {
  const char* name;
  const char* units;
  Columns columns; ///< also gives the length
  const double* data;
  const char* description;
};

void write_vectors(H5Group& group, std::initializer_list<VectorEntry> entries) {
  for (const VectorEntry& e : entries) {
    H5Dataset dataset = group.write_dataset(e.name, e.data, static_cast<hsize_t>(column_count(e.columns)));
    annotate(dataset, e.units, e.columns, e.description);
  }
}

/// m, I, l, d of one parameter set (BipedParams or RelativeErrors).
template <class Params>
void write_link_params(H5Group& parent, const char* name, const Params& p, bool relative,
                       const char* description) {
  H5Group group = parent.create_group(name);
  group.write_string_attribute("description", description);
  write_vectors(group, {{"m", relative ? "1" : "kg", Columns::kLinks, p.m.data(), "link masses"},
                        {"I", relative ? "1" : "kg m^2", Columns::kLinks, p.I.data(),
                         "link inertias about the centre of mass"},
                        {"l", relative ? "1" : "m", Columns::kLinks, p.l.data(), "link lengths"},
                        {"d", relative ? "1" : "m", Columns::kLinks, p.d.data(),
                         "centre-of-mass offset from the link's proximal joint (chain order)"}});
}

std::array<double, 6> boundary_values(const QuinticBoundary& q) {
  return {q.start, q.end, q.v_start, q.v_end, q.a_start, q.a_end};
}

// ---------------------------------------------------------------------------------------
// Trajectory

struct SeriesView {
  const double* data;
  Eigen::Index rows, cols;
};

template <auto Member> SeriesView view_of(const SimulationResult& result) {
  const auto& series = result.*Member;
  return {series.data(), series.rows(), series.cols()};
}

struct TrajectoryField {
  const char* name;
  const char* units;
  Columns columns; ///< kNone: a 1-D dataset of N values
  SeriesView (*view)(const SimulationResult&);
  const char* description;
  const char* note;
};

constexpr TrajectoryField kTrajectoryFields[] = {
    {"t", "s", Columns::kNone, view_of<&SimulationResult::t>, "output times", nullptr},
    {"theta", "rad", Columns::kLinks, view_of<&SimulationResult::theta>,
     "absolute link angles from the upward vertical, positive towards +x", nullptr},
    {"theta_dot", "rad/s", Columns::kLinks, view_of<&SimulationResult::theta_dot>, "link angular velocities",
     nullptr},
    {"theta_ddot", "rad/s^2", Columns::kLinks, view_of<&SimulationResult::theta_ddot>,
     "link angular accelerations", nullptr},
    {"T", "N m", Columns::kLinks, view_of<&SimulationResult::T>, "generalized torques conjugate to theta",
     nullptr},
    {"tau", "N m", Columns::kActuators, view_of<&SimulationResult::tau>,
     "actuator torques conjugate to the anatomical joint angles (rear ankle passive)", nullptr},
    {"p", "m, m, rad", Columns::kCoords, view_of<&SimulationResult::p>,
     "independent coordinates (x_h, y_h, theta_3)", nullptr},
    {"p_dot", "m/s, m/s, rad/s", Columns::kCoords, view_of<&SimulationResult::p_dot>, "time derivative of p",
     nullptr},
    {"p_ref", "m, m, rad", Columns::kCoords, view_of<&SimulationResult::p_ref>, "reference p_d", nullptr},
    {"p_dot_ref", "m/s, m/s, rad/s", Columns::kCoords, view_of<&SimulationResult::p_dot_ref>,
     "time derivative of p_d", nullptr},
    {"e", "m, m, rad", Columns::kCoords, view_of<&SimulationResult::e>, "tracking error e = p - p_d",
     nullptr},
    {"s", "m/s, m/s, rad/s", Columns::kCoords, view_of<&SimulationResult::s>, "sliding variable (14)",
     nullptr},
    {"lambda", "N", Columns::kPlanar, view_of<&SimulationResult::lambda>,
     "constraint force on the front foot tip (equals grf_front)", nullptr},
    {"grf_rear", "N", Columns::kPlanar, view_of<&SimulationResult::grf_rear>,
     "ground force on the rear foot (x forward, y up)", nullptr},
    {"grf_front", "N", Columns::kPlanar, view_of<&SimulationResult::grf_front>,
     "ground force on the front foot (x forward, y up)", nullptr},
    {"mu_required", "1", Columns::kNone, view_of<&SimulationResult::mu_required>,
     "required friction coefficient: max over both feet of |F_x| / F_y",
     "+inf (IEEE) where a normal force F_y <= 0, i.e. contact lost; stored as is"},
    {"mu_com_bound", "1", Columns::kNone, view_of<&SimulationResult::mu_com_bound>,
     "|F_x| / F_y of the total ground force M (a_com - g): the least friction coefficient any "
     "distribution between the feet can need",
     "+inf (IEEE) where the total normal force F_y <= 0"},
    {"delta_D", "N m", Columns::kLinks, view_of<&SimulationResult::delta_D>,
     "torque-space uncertainty of the equivalent control, T_hat - T* (src/control/README.md)", nullptr},
    {"C_delta_D", "m/s^2, m/s^2, rad/s^2", Columns::kCoords, view_of<&SimulationResult::C_delta_D>,
     "C Delta_D, the s-space disturbance the switching term must cancel", nullptr},
    {"switching_gain", "m/s^2, m/s^2, rad/s^2", Columns::kCoords, view_of<&SimulationResult::switching_gain>,
     "(|C_hat| eta)_i + sigma_i, the amplitude of the switching term", nullptr},
    {"K_diag", "1", Columns::kCoords, view_of<&SimulationResult::K_diag>,
     "diagonal K_ii of K = C C_hat^- (the paper's K_min bounds it from below)", nullptr},
    {"K_coupling", "m/s^2, m/s^2, rad/s^2", Columns::kCoords, view_of<&SimulationResult::K_coupling>,
     "sum_{j != i} |K_ij| ((|C_hat| eta)_j + sigma_j): other rows' switching leaking into row i", nullptr},
};

void validate_trajectory(const SimulationResult& result) {
  const Eigen::Index n = result.t.size();
  for (const TrajectoryField& f : kTrajectoryFields) {
    const SeriesView v = f.view(result);
    const Eigen::Index k = column_count(f.columns);
    const bool shape_ok = (v.rows == n && v.cols == k) || (n == 0 && v.rows == 0);
    if (!shape_ok)
      throw std::invalid_argument("write_simulation: trajectory/" + std::string(f.name) + " is " +
                                  std::to_string(v.rows) + " x " + std::to_string(v.cols) + ", expected " +
                                  std::to_string(n) + " x " + std::to_string(k));
  }
}

void write_trajectory(H5Group& parent, const SimulationResult& result) {
  H5Group group = parent.create_group("trajectory");
  const auto n = static_cast<hsize_t>(result.t.size());
  for (const TrajectoryField& f : kTrajectoryFields) {
    const SeriesView v = f.view(result);
    H5Dataset dataset =
        f.columns == Columns::kNone
            ? group.write_dataset(f.name, v.data, n)
            : group.write_dataset(f.name, v.data, n, static_cast<hsize_t>(column_count(f.columns)));
    annotate(dataset, f.units, f.columns, f.description);
    if (f.note != nullptr) dataset.write_string_attribute("note", f.note);
  }
}

// ---------------------------------------------------------------------------------------
// Groups of the study

void write_root_attributes(H5Group& root, const CampaignStudy& study, const SimulationResult& result) {
  write_provenance(root, "", study);
  root.write_double_attribute("L", study.robot.L);
  root.write_double_attribute("g", study.robot.g);
  root.write_string_attribute("status", to_string(result.status));
  root.write_int_attribute("status_code", static_cast<int>(result.status));
  root.write_string_attribute("message", result.message);
  if (result.failure_row >= 0 && result.t.size() > 0)
    // The series end at the row showing a slip or a lost contact: nothing after the failure.
    root.write_double_attribute("failure_time", result.t[result.t.size() - 1]);
  root.write_string_attribute("mode", to_string(study.perturbation.mode));
  root.write_int_attribute("steps", result.steps);
  root.write_int_attribute("rhs_evaluations", result.rhs_evaluations);
  root.write_double_attribute("wall_time", result.wall_time);
}

void write_params(H5Group& root, const CampaignStudy& study, const SimulationResult& result) {
  H5Group group = root.create_group("params");
  write_link_params(group, "true", result.true_params, false, "plant parameters");
  write_link_params(group, "estimate", result.estimate_params, false, "controller's model parameters");
  write_link_params(group, "relative_error", study.perturbation.errors, true,
                    "signed relative errors E of the study (phi -> (1 + E) phi)");
}

void write_controller(H5Group& root, const ControllerConfig& c, const Vec3* nu) {
  H5Group group = root.create_group("controller");
  write_vectors(
      group, {{"Lambda", "1/s", Columns::kCoords, c.Lambda.data(), "diagonal of Lambda (14)"},
              {"alpha", "s/m, s/m, s/rad", Columns::kCoords, c.alpha.data(),
               "tanh slopes (18), as used (resolved through (21) if alpha_from_epsilon)"},
              {"sigma", "m/s^2, m/s^2, rad/s^2", Columns::kCoords, c.sigma.data(), "robustness margins"},
              {"eta", "N m", Columns::kLinks, c.eta.data(), "torque-space uncertainty bounds"},
              {"epsilon", "m/s, m/s, rad/s", Columns::kCoords, c.epsilon.data(), "boundary-layer widths"}});
  if (nu != nullptr) {
    write_vectors(group, {{"nu", "1", Columns::kCoords, nu->data(), "nu_i of (20) used for alpha"}});
  }
  write_setting_attributes(group, c); // k_min, switching, alpha_from_epsilon (0/1), alpha_safety, ...
}

void write_reference(H5Group& root, const ReferenceConfig& reference) {
  H5Group group = root.create_group("reference");
  write_setting_attributes(group, reference); // duration
  const std::array<double, 6> x_h = boundary_values(reference.x_h), y_h = boundary_values(reference.y_h),
                              theta_3 = boundary_values(reference.theta_3);
  const char* const length_units = "m, m, m/s, m/s, m/s^2, m/s^2";
  write_vectors(group, {{"x_h", length_units, Columns::kQuintic, x_h.data(), "quintic boundary data of x_h"},
                        {"y_h", length_units, Columns::kQuintic, y_h.data(), "quintic boundary data of y_h"},
                        {"theta_3", "rad, rad, rad/s, rad/s, rad/s^2, rad/s^2", Columns::kQuintic,
                         theta_3.data(), "quintic boundary data of theta_3"}});
}

void write_integrator(H5Group& root, const IntegratorConfig& integrator) {
  H5Group group = root.create_group("integrator");
  write_setting_attributes(group, integrator); // stepper, abs_tol, rel_tol, dt_output, dt_fixed, max_steps
}

void write_initial(H5Group& root, const InitialStateConfig& initial) {
  H5Group group = root.create_group("initial");
  write_vectors(group, {{"p_error", "m, m, rad", Columns::kCoords, initial.p_error.data(), "p(0) - p_d(0)"},
                        {"p_dot_error", "m/s, m/s, rad/s", Columns::kCoords, initial.p_dot_error.data(),
                         "p_dot(0) - p_dot_d(0)"}});
}

/// /implementation, only when an effect is on (an ideal run's file is as before): the scalar
/// settings as attributes, the per-actuator ones as datasets, and where a slip began.
void write_implementation(H5Group& root, const ImplementationConfig& c, const SimulationResult& result) {
  H5Group group = root.create_group("implementation");
  write_setting_attributes(group, c); // control_rate, delay, actuator_lag, rate_limit, ground_mu, ...
  write_vectors(group, {{"torque_limit", "N m", Columns::kActuators, c.torque_limit.data(),
                         "|tau| limit per actuator, 0 = unlimited"},
                        {"joint_viscous", "N m s/rad", Columns::kActuators, c.joint_viscous.data(),
                         "plant-only viscous joint friction"},
                        {"joint_coulomb", "N m", Columns::kActuators, c.joint_coulomb.data(),
                         "plant-only Coulomb joint friction"}});
  if (result.status == SimStatus::kSlip) {
    group.write_double_attribute("slip_time", result.slip_time);
    group.write_int_attribute("slip_foot", result.slip_foot);
    group.write_double_attribute("slip_ratio", result.slip_ratio);
  }
}

} // namespace

void write_simulation(H5Group& root, const CampaignStudy& study, const SimulationResult& result) {
  validate_trajectory(result);
  write_root_attributes(root, study, result);
  write_params(root, study, result);
  write_configuration(root, study, result.controller, &result.nu);
  if (!study.implementation.ideal()) write_implementation(root, study.implementation, result);
  write_trajectory(root, result);
}

void write_configuration(H5Group& root, const CampaignStudy& study, const ControllerConfig& controller,
                         const Vec3* nu) {
  write_controller(root, controller, nu);
  write_reference(root, study.reference);
  write_integrator(root, study.integrator);
  write_initial(root, study.initial);
}

void write_parameter_group(H5Group& parent, const char* name, const BipedParams& params,
                           const char* description) {
  write_link_params(parent, name, params, false, description);
}

void write_simulation(const std::string& path, const CampaignStudy& study, const SimulationResult& result) {
  validate_trajectory(result); // before any file is touched
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        H5File file = H5File::create(tmp, H5File::Create::kTruncate);
        {
          H5Group root = file.root();
          write_simulation(root, study, result);
        }
        file.close();
      },
      true); // simulate replaces its output, and only on success
}

} // namespace bipedmc
