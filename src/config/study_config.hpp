// A complete study: the aggregate of every module's configuration.  Each module owns its
// settings (control/controller_config.hpp, reference/reference_config.hpp,
// sim/integrator_config.hpp, uq/uncertainty_config.hpp, campaign/campaign_config.hpp,
// design/design_config.hpp, tune/tune_config.hpp); this header only puts them together.
// Only config/, io/ and cli/ include it: the other modules take the part they use
// (sim/scenario.hpp, config/campaign_study.hpp).  Units are SI (m, kg, s, N, N m, rad).
#pragma once

#include "config/campaign_study.hpp"
#include "design/design_config.hpp"
#include "tune/tune_config.hpp"

namespace bipedmc {

/// Everything needed to reproduce a run: the campaign study plus the settings of
/// `bipedmc design` and `bipedmc tune`.
struct StudyConfig : CampaignStudy {
  TuneConfig tune; ///< read by `bipedmc tune` only
  DesignConfig design;
};

} // namespace bipedmc
