// Pareto set of minimised objectives (src/tune/README.md, "Pareto set").
#pragma once

#include <vector>

namespace bipedmc {

/// True when a dominates b: a_k <= b_k for every k and a_k < b_k for at least one (all
/// objectives minimised; NaN counts as +inf).  a and b have the same size.
bool dominates(const std::vector<double>& a, const std::vector<double>& b);

/// Flag per point: 1 when no other point dominates it.  Points with equal objectives do not
/// dominate each other, so duplicates are all in the set.  O(n^2 k), n = points.size().
std::vector<char> pareto_set(const std::vector<std::vector<double>>& points);

} // namespace bipedmc
