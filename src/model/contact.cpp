#include "model/contact.hpp"

#include <cmath>
#include <limits>

namespace bipedmc {

// r_com = (1/M) sum_j m_j r_j, r_j = sum_{i<j} a_i l_i u(th_i) + d_j u(th_j), so
// d r_com / d th_i = (m_i d_i + a_i l_i sum_{k>i} m_k) / M * u'(th_i) = g_i / (M g) u'(th_i),
// with u' = (cos, -sin) and g_i of (A3).
Mat25 com_jacobian(const BipedModel& model, const Vec5& theta) {
  const double scale = 1.0 / (model.params.total_mass() * model.params.g);
  Mat25 Jc;
  for (int i = 0; i < kNumLinks; ++i) {
    Jc(0, i) = scale * model.gc[i] * std::cos(theta[i]);
    Jc(1, i) = -scale * model.gc[i] * std::sin(theta[i]);
  }
  return Jc;
}

Vec2 com_acceleration(const BipedModel& model, const Vec5& theta, const Vec5& theta_dot,
                      const Vec5& theta_ddot) {
  const double scale = 1.0 / (model.params.total_mass() * model.params.g);
  Vec2 a = Vec2::Zero();
  for (int i = 0; i < kNumLinks; ++i) {
    const double c = std::cos(theta[i]), s = std::sin(theta[i]);
    const double w2 = theta_dot[i] * theta_dot[i];
    a.x() += scale * model.gc[i] * (c * theta_ddot[i] - s * w2);
    a.y() += scale * model.gc[i] * (-s * theta_ddot[i] - c * w2);
  }
  return a;
}

Vec2 rear_ground_reaction(const BipedModel& model, const Vec2& a_com, const Vec2& lambda) {
  const double M = model.params.total_mass();
  return M * (a_com + Vec2(0.0, model.params.g)) - lambda;
}

double friction_ratio(const Vec2& F) {
  if (!(F.y() > 0.0)) return std::numeric_limits<double>::infinity();
  return std::abs(F.x()) / F.y();
}

} // namespace bipedmc
