#include "config/study_config.hpp"

namespace bipedmc {

const char* to_string(UncertaintyMode mode) {
  return mode == UncertaintyMode::kModelError ? "model_error" : "plant_variation";
}

const char* to_string(Switching s) {
  return s == Switching::kTanh ? "tanh" : "sign";
}

const char* to_string(TorqueDistribution d) {
  switch (d) {
  case TorqueDistribution::kPseudoInverse: return "pseudo_inverse";
  case TorqueDistribution::kFrictionOptimal: return "friction_optimal";
  case TorqueDistribution::kMinActuatorTorque: return "min_actuator_torque";
  }
  return "unknown";
}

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

const char* to_string(GainDesign d) {
  switch (d) {
  case GainDesign::kGrid: return "grid";
  case GainDesign::kLatinHypercube: return "lhs";
  }
  return "unknown";
}

} // namespace bipedmc
