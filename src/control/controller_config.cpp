#include "control/controller_config.hpp"

namespace bipedmc {

const char* to_string(Switching s) {
  return choice_name(kSwitchingChoices, s);
}

const char* to_string(TorqueDistribution d) {
  return choice_name(kTorqueDistributionChoices, d);
}

} // namespace bipedmc
