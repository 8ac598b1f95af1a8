#include "reference/quintic.hpp"

namespace bipedmc {

Quintic::Quintic(const QuinticBoundary& b, double T) {
  // c0..c2 from the start; c3..c5 from the end conditions (closed form of the 3x3 system).
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const double h = b.end - b.start;
  c_[0] = b.start;
  c_[1] = b.v_start;
  c_[2] = 0.5 * b.a_start;
  c_[3] = (20.0 * h - (8.0 * b.v_end + 12.0 * b.v_start) * T - (3.0 * b.a_start - b.a_end) * T2) / (2.0 * T3);
  c_[4] = (-30.0 * h + (14.0 * b.v_end + 16.0 * b.v_start) * T + (3.0 * b.a_start - 2.0 * b.a_end) * T2) /
          (2.0 * T4);
  c_[5] = (12.0 * h - 6.0 * (b.v_end + b.v_start) * T + (b.a_end - b.a_start) * T2) / (2.0 * T5);
}

void Quintic::evaluate(double t, double& q, double& qd, double& qdd) const {
  q = c_[0] + t * (c_[1] + t * (c_[2] + t * (c_[3] + t * (c_[4] + t * c_[5]))));
  qd = c_[1] + t * (2.0 * c_[2] + t * (3.0 * c_[3] + t * (4.0 * c_[4] + t * 5.0 * c_[5])));
  qdd = 2.0 * c_[2] + t * (6.0 * c_[3] + t * (12.0 * c_[4] + t * 20.0 * c_[5]));
}

} // namespace bipedmc
