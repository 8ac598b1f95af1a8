// The variants of the closed loop the fused-path tests run over (tests/test_fused_closed_loop.cpp,
// tests/test_fused_recorder.cpp), and how they record a worst error.
#pragma once

#include <cstdio>
#include <string>

#include "config/study_config.hpp"
#include "control/torque_distribution.hpp"

namespace bipedmc::test {

/// f(name, distribution, switching, mode) for every torque distribution, both switching laws
/// and both perturbation modes, in that nesting.
template <class F> void for_each_loop_variant(F&& f) {
  for (const auto& [name, distribution] : kTorqueDistributionChoices) {
    for (Switching switching : {Switching::kTanh, Switching::kSign}) {
      for (UncertaintyMode mode : {UncertaintyMode::kModelError, UncertaintyMode::kPlantVariation})
        f(std::string(name), distribution, switching, mode);
    }
  }
}

/// v as "%.2e", for RecordProperty.
inline std::string scientific(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", v);
  return buf;
}

} // namespace bipedmc::test
