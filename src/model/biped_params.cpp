#include "model/biped_params.hpp"

#include <cmath>
#include <sstream>

namespace bipedmc {

BipedParams table1_params() {
  // Table 1 of the paper: torso, thigh, leg (shank); d from the lower joint.
  constexpr double m_torso = 14.79, m_thigh = 5.28, m_shank = 2.23;   // kg
  constexpr double I_link = 3.30e-2;                                  // kg m^2, all links
  constexpr double l_torso = 0.486, l_thigh = 0.302, l_shank = 0.332; // m
  constexpr double d_torso = 0.282, d_thigh = 0.236, d_shank = 0.189; // m
  BipedParams p;
  p.m << m_shank, m_thigh, m_torso, m_thigh, m_shank;
  p.I << I_link, I_link, I_link, I_link, I_link;
  p.l << l_shank, l_thigh, l_torso, l_thigh, l_shank;
  // Rear leg and torso: the proximal joint in chain order is the lower joint.
  // Front leg: the proximal joint (hip for the thigh, knee for the shank) is the upper one.
  p.d << d_shank, d_thigh, d_torso, l_thigh - d_thigh, l_shank - d_shank;
  p.g = 9.81;
  p.L = 0.68;
  return p;
}

BipedParams perturbed(const BipedParams& nominal, const RelativeErrors& E) {
  BipedParams p = nominal;
  p.m = nominal.m.cwiseProduct(Vec5::Ones() + E.m);
  p.I = nominal.I.cwiseProduct(Vec5::Ones() + E.I);
  p.l = nominal.l.cwiseProduct(Vec5::Ones() + E.l);
  p.d = nominal.d.cwiseProduct(Vec5::Ones() + E.d);
  return p;
}

std::string validate(const BipedParams& params) {
  std::ostringstream msg;
  for (int i = 0; i < kNumLinks; ++i) {
    const char* name = kLinkNames[static_cast<size_t>(i)];
    if (!(std::isfinite(params.m[i]) && params.m[i] > 0.0)) {
      msg << "mass of link " << i + 1 << " (" << name << ") must be > 0, got " << params.m[i];
      return msg.str();
    }
    if (!(std::isfinite(params.I[i]) && params.I[i] > 0.0)) {
      msg << "inertia of link " << i + 1 << " (" << name << ") must be > 0, got " << params.I[i];
      return msg.str();
    }
    if (!(std::isfinite(params.l[i]) && params.l[i] > 0.0)) {
      msg << "length of link " << i + 1 << " (" << name << ") must be > 0, got " << params.l[i];
      return msg.str();
    }
    if (!(std::isfinite(params.d[i]) && params.d[i] >= 0.0 && params.d[i] <= params.l[i])) {
      msg << "centre-of-mass offset of link " << i + 1 << " (" << name << ") must lie in [0, l] = [0, "
          << params.l[i] << "], got " << params.d[i];
      return msg.str();
    }
  }
  if (!(std::isfinite(params.g) && params.g > 0.0)) {
    msg << "g must be > 0, got " << params.g;
    return msg.str();
  }
  if (!(std::isfinite(params.L) && params.L > 0.0)) {
    msg << "step length L must be > 0, got " << params.L;
    return msg.str();
  }
  return {};
}

} // namespace bipedmc
