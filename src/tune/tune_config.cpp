#include "tune/tune_config.hpp"

namespace bipedmc {

const char* to_string(GainDesign d) {
  switch (d) {
  case GainDesign::kGrid: return "grid";
  case GainDesign::kLatinHypercube: return "lhs";
  }
  return "unknown";
}

} // namespace bipedmc
