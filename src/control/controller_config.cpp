#include "control/controller_config.hpp"

namespace bipedmc {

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

} // namespace bipedmc
