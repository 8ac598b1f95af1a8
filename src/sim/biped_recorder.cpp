#include "sim/biped_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>

#include "control/sliding_mode_controller.hpp"
#include "model/actuation.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/contact.hpp"

namespace bipedmc {

BipedRecorder::BipedRecorder(const ClosedLoop& loop, LoopWorkspace& ws, SimulationResult& r, int n)
    : loop_(loop), ws_(ws), r_(r) {
  r.t.resize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T})
    s->resize(n, kNumLinks);
  r.tau.resize(n, kNumActuators);
  for (Series* s : {&r.p, &r.p_dot, &r.p_ref, &r.p_dot_ref, &r.e, &r.s})
    s->resize(n, kNumCoords);
  for (Series* s : {&r.lambda, &r.grf_rear, &r.grf_front})
    s->resize(n, 2);
  r.mu_required.resize(n);
  r.mu_com_bound.resize(n);
  r.delta_D.resize(n, kNumLinks);
  for (Series* s : {&r.C_delta_D, &r.switching_gain, &r.K_diag, &r.K_coupling})
    s->resize(n, kNumCoords);
}

void BipedRecorder::truncate() const {
  truncate_rows(r_, rows_);
}

void truncate_rows(SimulationResult& r, int n) {
  r.t.conservativeResize(n);
  for (Series* s : {&r.theta, &r.theta_dot, &r.theta_ddot, &r.T, &r.tau, &r.p, &r.p_dot, &r.p_ref,
                    &r.p_dot_ref, &r.e, &r.s, &r.lambda, &r.grf_rear, &r.grf_front, &r.delta_D, &r.C_delta_D,
                    &r.switching_gain, &r.K_diag, &r.K_coupling}) {
    s->conservativeResize(n, s->cols());
  }
  r.mu_required.conservativeResize(n);
  r.mu_com_bound.conservativeResize(n);
}

void BipedRecorder::operator()(const State& x, double t, int k) {
  loop_.evaluate(x, t, ws_);
  LoopWorkspace& ws = ws_;
  const LoopSnapshot& s = ws.snap;
  const BipedModel& plant = loop_.plant();
  RowValues v;
  // theta_ddot from (9), the front foot's force lambda from (12b) and the rear foot's from the
  // whole-body momentum balance F_rear + lambda + M g_vec = M a_com.
  v.theta_ddot = joint_acceleration(ws.plant, s.theta_dot, s.p_ddot);
  v.lambda = constraint_force(ws.plant, s.p_dot, s.T_plant);
  const Vec2 a_com = com_acceleration(plant, s.theta, s.theta_dot, v.theta_ddot);
  v.rear = rear_ground_reaction(plant, a_com, v.lambda);
  v.theta = s.theta;
  v.theta_dot = s.theta_dot;
  // The actuators' torque (the held, saturated, lagged one under sampled-data control).
  v.T = s.T_act;
  v.tau = s.has_tau_act ? s.tau_act : actuator_from_generalized(s.T_act);
  v.p = s.p;
  v.p_dot = s.p_dot;
  v.p_ref = s.ref.p;
  v.p_dot_ref = s.ref.p_dot;
  v.e = s.control.e;
  v.s = s.control.s;

  // Lyapunov diagnostics: T* = C^-(u - B p_dot) + H with the true model, K = C C_hat^-.
  // A null-space torque (C_hat T_null = 0) is part of the uncertainty the plant sees:
  // s_dot = C (T_eq + T_null - T*) - C C_hat^- k (src/control/README.md).
  const Mat35& C = ws.plant.C;
  const Mat35& C_hat = ws.controller.model_hat.C;
  const Vec5 T_star = pseudo_inverse_apply(C, s.control.u - ws.plant.B * s.p_dot) + ws.plant.h;
  v.delta_D = s.control.T_eq + s.control.T_null - T_star;
  const Mat3 CCt_hat = C_hat * C_hat.transpose();
  v.K = C * C_hat.transpose() * CCt_hat.llt().solve(Mat3::Identity());
  v.C_delta_D = C * v.delta_D;
  v.switching_gain = s.control.C_eta + loop_.controller().config().sigma;
  store(v, t, k);
}

void BipedRecorder::store(const RowValues& v, double t, int k) {
  SimulationResult& r = r_;
  r.t[k] = t;
  r.theta.row(k) = v.theta.transpose();
  r.theta_dot.row(k) = v.theta_dot.transpose();
  r.theta_ddot.row(k) = v.theta_ddot.transpose();
  r.T.row(k) = v.T.transpose();
  r.tau.row(k) = v.tau.transpose();
  r.p.row(k) = v.p.transpose();
  r.p_dot.row(k) = v.p_dot.transpose();
  r.p_ref.row(k) = v.p_ref.transpose();
  r.p_dot_ref.row(k) = v.p_dot_ref.transpose();
  r.e.row(k) = v.e.transpose();
  r.s.row(k) = v.s.transpose();
  r.lambda.row(k) = v.lambda.transpose();
  r.grf_front.row(k) = v.lambda.transpose();
  r.grf_rear.row(k) = v.rear.transpose();
  r.mu_required[k] = std::max(friction_ratio(v.rear), friction_ratio(v.lambda));
  r.mu_com_bound[k] = friction_ratio(v.rear + v.lambda);
  r.delta_D.row(k) = v.delta_D.transpose();
  r.C_delta_D.row(k) = v.C_delta_D.transpose();
  // Switching gain (|C_hat| eta)_i + sigma_i of k_i; (20) assumes K diagonal >= K_min, so
  // K_ii and the gain the other rows leak into row i, sum_{j != i} |K_ij| gain_j, say how
  // far that assumption holds.
  const Vec3& gain = v.switching_gain;
  r.switching_gain.row(k) = gain.transpose();
  for (int i = 0; i < kNumCoords; ++i) {
    r.K_diag(k, i) = v.K(i, i);
    r.K_coupling(k, i) = v.K.row(i).cwiseAbs().dot(gain.transpose()) - std::abs(v.K(i, i)) * gain[i];
  }
  check_row_finite(k, t);
  rows_ = k + 1;
}

void BipedRecorder::check_row_finite(int k, double t) const {
  const SimulationResult& r = r_;
  // mu_required and mu_com_bound are +inf, by definition, where a normal force is <= 0
  // (contact lost, reported by its own status); every other recorded value must be finite.
  const std::pair<const char*, const Series*> series[] = {{"theta", &r.theta},
                                                          {"theta_dot", &r.theta_dot},
                                                          {"theta_ddot", &r.theta_ddot},
                                                          {"T", &r.T},
                                                          {"tau", &r.tau},
                                                          {"p", &r.p},
                                                          {"p_dot", &r.p_dot},
                                                          {"p_ref", &r.p_ref},
                                                          {"p_dot_ref", &r.p_dot_ref},
                                                          {"e", &r.e},
                                                          {"s", &r.s},
                                                          {"grf_rear", &r.grf_rear},
                                                          {"grf_front", &r.grf_front},
                                                          {"delta_D", &r.delta_D},
                                                          {"C_delta_D", &r.C_delta_D},
                                                          {"switching_gain", &r.switching_gain},
                                                          {"K_diag", &r.K_diag},
                                                          {"K_coupling", &r.K_coupling}};
  for (const auto& [name, data] : series) {
    if (!data->row(k).allFinite()) throw_non_finite(name, t);
  }
  if (std::isnan(r.mu_required[k])) throw_non_finite("mu_required", t);
  if (std::isnan(r.mu_com_bound[k])) throw_non_finite("mu_com_bound", t);
}

} // namespace bipedmc
