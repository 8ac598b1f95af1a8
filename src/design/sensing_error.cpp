#include "design/sensing_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "model/biped_model.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"
#include "reference/dsp_reference.hpp"

namespace bipedmc {

namespace {

/// The bounds of implementation `im` with the reference's kinematics already in `b` (R_max,
/// B_max, max_theta_ddot).
void fill(SensingErrorBound& b, const ImplementationConfig& im, const Vec3& L) {
  const double f = im.control_rate, h = 1.0 / f;
  const Vec5 counts = im.encoder_resolution();
  Vec5 q = Vec5::Zero(); // quantization step 2 pi / counts [rad]
  for (int i = 0; i < kNumLinks; ++i)
    if (counts[i] > 0.0) q[i] = 2.0 * M_PI / counts[i];
  b.theta = 0.5 * q + 3.0 * im.noise_theta;
  b.filter_gain = 1.0;
  b.theta_dot_quantization = b.theta_dot_lag = Vec5::Zero();
  if (im.velocity == SensedVelocity::kMeasured) {
    b.theta_dot_noise = 3.0 * im.noise_theta_dot;
  } else {
    // y_j = (theta_m,j - theta_m,j-1) / h: an angle error bounded by q / 2 on both samples gives
    // q f_c, white noise sd gives sqrt(2) sd f_c; the difference lags by h / 2.  A first-order
    // filter y += a (x - y), a = 1 - exp(-h / T), passes white noise with the gain
    // sqrt(a / (2 - a)) (its stationary variance), taken for the quantization error too, and
    // lags by T more.
    if (im.velocity_filter > 0.0) {
      const double a = 1.0 - std::exp(-h / im.velocity_filter);
      b.filter_gain = std::sqrt(a / (2.0 - a));
    }
    b.theta_dot_quantization = b.filter_gain * q * f;
    b.theta_dot_noise = 3.0 * b.filter_gain * std::sqrt(2.0) * im.noise_theta * f;
    b.theta_dot_lag = (0.5 * h + im.velocity_filter) * b.max_theta_ddot;
  }
  b.theta_dot = b.theta_dot_quantization + b.theta_dot_noise + b.theta_dot_lag;
  b.p = b.R_max * b.theta;
  b.p_dot = b.R_max * b.theta_dot;
  b.s = b.p_dot + 2.0 * L.cwiseProduct(b.p);
  b.disturbance = 2.0 * L.cwiseProduct(b.p_dot) + L.cwiseProduct(L).cwiseProduct(b.p) + b.B_max * b.p_dot;
}

bool resolves(const SensingErrorBound& b, const Vec3& epsilon) {
  return (b.s.array() < epsilon.array()).all();
}

} // namespace

SensingErrorBound sensing_error_bound(const CampaignStudy& study, int reference_points) {
  SensingErrorBound b;
  const ImplementationConfig& im = study.implementation;
  b.sensing = im.sampled() && im.sensing();
  if (!b.sensing) return b;
  // The nominal robot along the reference: max |theta_ddot| (differences of theta_dot on the
  // grid), max |R| and max |B| (the velocity term of (16), C^- (u - B p_dot)).
  const BipedModel model = make_model(study.robot);
  const DspReference reference(study.reference);
  const int n = std::max(reference_points, 3);
  const double dt = reference.duration() / (n - 1);
  Vec5 previous = Vec5::Zero();
  ReducedDynamics rd;
  for (int j = 0; j < n; ++j) {
    const ReferencePoint ref = reference.at(dt * j);
    const InverseKinematics ik = inverse_kinematics(model.params, ref.p);
    if (ik.status != KinematicStatus::kOk) continue; // the design refuses such a reference itself
    const Mat35 R = task_jacobian(model.params, ik.theta);
    const Vec5 theta_dot = joint_velocity(R, constraint_jacobian(model.params, ik.theta), ref.p_dot);
    evaluate_reduced_dynamics(model, ik.theta, theta_dot, rd);
    b.R_max = b.R_max.cwiseMax(R.cwiseAbs());
    b.B_max = b.B_max.cwiseMax(rd.B.cwiseAbs());
    if (j > 0) b.max_theta_ddot = b.max_theta_ddot.cwiseMax(((theta_dot - previous) / dt).cwiseAbs());
    previous = theta_dot;
  }
  fill(b, im, study.controller.Lambda);
  return b;
}

std::string boundary_layer_problem(const SensingErrorBound& b, const CampaignStudy& study) {
  const Vec3& eps = study.controller.epsilon;
  if (!b.sensing || resolves(b, eps)) return "";
  const ImplementationConfig& im = study.implementation;
  const Vec3& L = study.controller.Lambda;
  std::ostringstream out;
  out << "the sensing error of the sliding variable s reaches the boundary layer (";
  bool first = true;
  for (int i = 0; i < kNumCoords; ++i) {
    if (b.s[i] < eps[i]) continue;
    out << (first ? "" : ", ") << kCoordNames[static_cast<size_t>(i)] << " " << b.s[i] << " >= epsilon "
        << eps[i];
    first = false;
  }
  out << "; theta_dot error up to [" << b.theta_dot.transpose() << "] rad/s = quantization ["
      << b.theta_dot_quantization.transpose() << "] + noise [" << b.theta_dot_noise.transpose() << "] + lag ["
      << b.theta_dot_lag.transpose()
      << "]): the controller cannot resolve its own boundary layer, so (20)-(21) "
      << "do not hold";
  // What would do, each change alone: the same bounds with another rate, resolution or filter.
  SensingErrorBound trial = b;
  std::vector<std::string> remedies;
  if (im.velocity == SensedVelocity::kDifference) {
    // The rates on a log grid (10 Hz .. 1 MHz) that resolve it: s(f) = a f + b / f + c is convex
    // in f, so they form one interval.
    double lo = 0.0, hi = 0.0;
    for (double f = 10.0; f <= 1e6; f *= std::pow(10.0, 0.05)) {
      ImplementationConfig other = im;
      other.control_rate = f;
      fill(trial, other, L);
      if (!resolves(trial, eps)) continue;
      if (lo == 0.0) lo = f;
      hi = f;
    }
    if (lo > 0.0) {
      std::ostringstream r;
      r << "a control rate in [" << lo << ", " << hi << "] Hz (a faster one is worse: the differenced "
        << "velocity's error grows as q f_c)";
      remedies.push_back(r.str());
    } else {
      out << "; no control rate from 10 Hz to 1 MHz does (faster: more quantization and noise, q f_c; "
             "slower: more lag)";
    }
    for (double T = 1e-5; T <= 0.1; T *= std::pow(10.0, 0.05)) {
      ImplementationConfig other = im;
      other.velocity_filter = T;
      fill(trial, other, L);
      if (!resolves(trial, eps)) continue;
      std::ostringstream r;
      r << "velocity_filter = " << T << " s";
      remedies.push_back(r.str());
      break;
    }
  }
  if ((im.encoder_resolution().array() > 0.0).any()) {
    for (int bits = 8; bits <= 32; ++bits) {
      ImplementationConfig other = im;
      other.encoder_counts = Vec5::Zero();
      other.encoder_bits = Vec5::Constant(static_cast<double>(bits));
      fill(trial, other, L);
      if (!resolves(trial, eps)) continue;
      std::ostringstream r;
      r << "encoder_bits = " << bits;
      remedies.push_back(r.str());
      break;
    }
  }
  {
    std::ostringstream r;
    Vec3 wider = eps; // only the coordinates that need it, 1 % above their s error
    for (int i = 0; i < kNumCoords; ++i)
      if (b.s[i] >= eps[i]) wider[i] = 1.01 * b.s[i];
    r << "controller.epsilon >= [" << wider.transpose() << "] (a wider tracking bound)";
    remedies.push_back(r.str());
  }
  out << "; each alone would do: ";
  for (size_t k = 0; k < remedies.size(); ++k)
    out << (k ? "; or " : "") << remedies[k];
  return out.str();
}

} // namespace bipedmc
