// Settings of the DSP reference p_d(t) (src/reference/README.md).  Units are SI.
#pragma once



namespace bipedmc {

/// Boundary data of one coordinate's quintic over the DSP [unit, unit/s, unit/s^2].
struct QuinticBoundary {
  double start = 0.0, end = 0.0;
  double v_start = 0.0, v_end = 0.0;
  double a_start = 0.0, a_end = 0.0;
};

/// DSP reference p_d(t) = (x_h, y_h, theta_3): one quintic per coordinate (C^2 at
/// both ends by construction, src/reference/README.md for the design and its numbers).
struct ReferenceConfig {
  double duration = 0.1; ///< DSP duration [s]
  // Defaults: the design of src/reference/README.md.
  QuinticBoundary x_h{0.31, 0.41, 0.85, 1.00, 1.0, -1.0};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary y_h{0.42, 0.435, 0.00, 0.25, 5.5, 2.5};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary theta_3{0.05, 0.00, 0.00, -0.35, 5.0, 5.0}; ///< [rad], [rad/s], [rad/s^2]
};

} // namespace bipedmc
