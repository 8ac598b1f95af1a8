#include "tune/pareto.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace bipedmc {

namespace {

double as_minimised(double x) {
  return std::isnan(x) ? std::numeric_limits<double>::infinity() : x;
}

} // namespace

bool dominates(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("dominates: points of different dimension");
  bool strictly = false;
  for (size_t k = 0; k < a.size(); ++k) {
    const double x = as_minimised(a[k]), y = as_minimised(b[k]);
    if (x > y) return false;
    strictly = strictly || x < y;
  }
  return strictly;
}

std::vector<char> pareto_set(const std::vector<std::vector<double>>& points) {
  std::vector<char> front(points.size(), 1);
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t j = 0; j < points.size() && front[i]; ++j) {
      if (j != i && dominates(points[j], points[i])) front[i] = 0;
    }
  }
  return front;
}

} // namespace bipedmc
