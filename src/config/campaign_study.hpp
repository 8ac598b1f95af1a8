// What a campaign (and every command that samples the uncertainty box) reads of a study:
// the aggregate of the scenario, the uncertainty box and the campaign settings.
#pragma once

#include <string>

#include "campaign/campaign_config.hpp"
#include "report/compare_config.hpp"
#include "requirements/requirements_config.hpp"
#include "sim/scenario.hpp"
#include "uq/uncertainty_config.hpp"

namespace bipedmc {

/// A scenario with its uncertainty box, the campaign settings and the study's identity.
struct CampaignStudy : Scenario {
  std::string name = "unnamed";
  std::string description;
  UncertaintyConfig uncertainty;
  CampaignConfig campaign;
  RequirementsConfig requirements; ///< what every sample must meet, the yield (none by default)
  CompareConfig compare;           ///< equivalence margins of `compare` with this study as candidate
  std::string source_path;         ///< study file it was read from
  std::string source_text;         ///< the study file's text, stored in every output
};

/// The study's file for messages ("<file>: key '...': ..."): its path, or its name when it was
/// parsed from text.
inline std::string study_file_name(const CampaignStudy& study) {
  return study.source_path.empty() ? study.name : study.source_path;
}

} // namespace bipedmc
