// Gaussian copula: correlation between sampled coordinates with their marginals kept (e.g. the
// mass and the inertia of the same link, estimated from the same CAD model, err together).
//
// A unit point u in (0,1)^d is mapped to z = Phi^-1(u) (independent standard normals), then
// w = L z with L L^T = R the correlation matrix (Cholesky, Eigen), then u' = Phi(w): u' has
// uniform marginals and the normal-scores correlation R, and the marginals' inverse CDFs
// (marginals.hpp) turn it into the coordinates.  The rank correlation of two coordinates is
// then rho_S = (6 / pi) asin(R_ij / 2) whatever the marginals (Kruskal 1958).  The identity R
// leaves u unchanged (to rounding), so the default keeps the independent box.  With an LHS or
// Sobol' design the correlated coordinates lose their exact stratification (each stays
// uniform in distribution); Iman-Conover reordering would keep it and is not implemented.
#pragma once

#include <Eigen/Dense>

namespace bipedmc::uq {

class GaussianCopula {
public:
  /// R: symmetric positive definite with unit diagonal.  Throws std::invalid_argument
  /// otherwise (naming the entry or "not positive definite").
  explicit GaussianCopula(const Eigen::MatrixXd& correlation);

  int dimension() const { return static_cast<int>(l_.rows()); }
  /// u' from u (d values in [0, 1]; 0 and 1 are clamped to 2^-53 and 1 - 2^-53), in place.
  void apply(double* u) const;

private:
  Eigen::MatrixXd l_; ///< lower Cholesky factor of R
  bool identity_ = true;
};

} // namespace bipedmc::uq
