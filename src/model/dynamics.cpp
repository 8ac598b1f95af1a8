#include "model/dynamics.hpp"

#include <cmath>

#include "model/kinematics.hpp"

namespace bipedmc {

Mat5 mass_matrix(const BipedModel& model, const LinkTrig& t) {
  Mat5 D;
  for (int i = 0; i < kNumLinks; ++i) {
    D(i, i) = model.P(i, i);
    for (int j = i + 1; j < kNumLinks; ++j) {
      D(i, j) = model.P(i, j) * (t.c[i] * t.c[j] + t.s[i] * t.s[j]);
      D(j, i) = D(i, j);
    }
  }
  return D;
}

Mat5 mass_matrix(const BipedModel& model, const Vec5& theta) {
  return mass_matrix(model, link_trig(theta));
}

Mat5 coriolis_matrix(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot) {
  Mat5 H;
  for (int i = 0; i < kNumLinks; ++i) {
    for (int j = 0; j < kNumLinks; ++j) {
      H(i, j) = model.P(i, j) * std::sin(theta[i] - theta[j]) * theta_dot[j];
    }
  }
  return H;
}

Vec5 gravity_vector(const BipedModel& model, const Vec5& theta) {
  Vec5 G;
  for (int i = 0; i < kNumLinks; ++i)
    G[i] = -model.gc[i] * std::sin(theta[i]);
  return G;
}

Vec5 bias_forces(const BipedModel& model, const LinkTrig& t, const Vec5& theta_dot) {
  // sum_j p_ij sin(theta_i - theta_j) theta_dot_j^2 - g_i sin(theta_i), without forming H.
  Vec5 h;
  for (int i = 0; i < kNumLinks; ++i) {
    double acc = -model.gc[i] * t.s[i];
    for (int j = 0; j < kNumLinks; ++j) {
      if (j != i) acc += model.P(i, j) * (t.s[i] * t.c[j] - t.c[i] * t.s[j]) * theta_dot[j] * theta_dot[j];
    }
    h[i] = acc;
  }
  return h;
}

Vec5 bias_forces(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot) {
  return bias_forces(model, link_trig(theta), theta_dot);
}

double kinetic_energy(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot) {
  return 0.5 * theta_dot.dot(mass_matrix(model, theta) * theta_dot);
}

double potential_energy(const BipedModel& model, const Vec5& theta) {
  const auto com = link_com_positions(model.params, theta);
  return model.params.g * com.row(1).dot(model.params.m);
}

} // namespace bipedmc
