#include "uq/uncertainty_config.hpp"

namespace bipedmc {

const char* to_string(SamplingDesign d) {
  switch (d) {
  case SamplingDesign::kRandom: return "random";
  case SamplingDesign::kLatinHypercube: return "lhs";
  case SamplingDesign::kSobol: return "sobol";
  case SamplingDesign::kCorners: return "corners";
  }
  return "unknown";
}

const char* to_string(BoundSide s) {
  return s == BoundSide::kSymmetric ? "symmetric" : "one_sided";
}

} // namespace bipedmc
