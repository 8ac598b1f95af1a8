// Everything one closed-loop DSP simulation needs: the robot, the parameter error, the
// controller, the reference, the initial state and the integrator.
#pragma once

#include "control/controller_config.hpp"
#include "model/biped_params.hpp"
#include "reference/reference_config.hpp"
#include "sim/implementation_config.hpp"
#include "sim/initial_state_config.hpp"
#include "sim/integrator_config.hpp"
#include "sim/perturbation_config.hpp"

namespace bipedmc {

/// The physics of one run.  A study (config/study_config.hpp) extends it with the
/// uncertainty box and the settings of the commands that run many of them.
struct Scenario {
  BipedParams robot = table1_params(); ///< nominal robot (Table 1 unless overridden)
  PerturbationConfig perturbation;
  ControllerConfig controller;
  ReferenceConfig reference;
  InitialStateConfig initial;
  IntegratorConfig integrator;
  ImplementationConfig implementation; ///< the controller as it runs on a robot (all off: ideal)
};

} // namespace bipedmc
