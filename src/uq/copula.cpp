#include "uq/copula.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <boost/math/distributions/normal.hpp>

namespace bipedmc::uq {

GaussianCopula::GaussianCopula(const Eigen::MatrixXd& r) {
  if (r.rows() != r.cols() || r.rows() < 1) throw std::invalid_argument("copula: correlation must be square");
  for (Eigen::Index i = 0; i < r.rows(); ++i)
    for (Eigen::Index j = 0; j < r.cols(); ++j) {
      const std::string where = "copula: correlation(" + std::to_string(i) + ", " + std::to_string(j) + ")";
      if (!std::isfinite(r(i, j))) throw std::invalid_argument(where + " is not finite");
      if (i == j && r(i, j) != 1.0) throw std::invalid_argument(where + " must be 1");
      if (r(i, j) != r(j, i)) throw std::invalid_argument(where + " differs from its transpose");
      if (i != j && std::abs(r(i, j)) >= 1.0) throw std::invalid_argument(where + " must lie in (-1, 1)");
      if (i != j && r(i, j) != 0.0) identity_ = false;
    }
  const Eigen::LLT<Eigen::MatrixXd> llt(r);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("copula: correlation not positive definite");
  l_ = llt.matrixL();
}

void GaussianCopula::apply(double* u) const {
  if (identity_) return; // independent coordinates: u unchanged, bit for bit
  const boost::math::normal_distribution<double> n;
  const Eigen::Index d = l_.rows();
  Eigen::VectorXd z(d);
  for (Eigen::Index i = 0; i < d; ++i)
    z(i) = boost::math::quantile(n, std::clamp(u[i], 0x1.0p-53, 1.0 - 0x1.0p-53));
  const Eigen::VectorXd w = l_.triangularView<Eigen::Lower>() * z;
  for (Eigen::Index i = 0; i < d; ++i)
    u[i] = boost::math::cdf(n, w(i));
}

} // namespace bipedmc::uq
