// Structural choices of robust synthesis (src/synthesis/README.md, "Structural choices"): the
// torque distribution and the start of the integral of (14) are choices, not numbers, so the
// synthesis runs once per combination of the values [synthesis] lists and keeps the best.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "control/controller_config.hpp"
#include "margin/margin_config.hpp"
#include "synthesis/robust_synthesis.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

struct Structure {
  TorqueDistribution distribution = TorqueDistribution::kPseudoInverse;
  IntegralStart integral_start = IntegralStart::kZero;
};

/// "friction_optimal, integral_start sliding".
std::string structure_label(const Structure& s);

/// Whether [synthesis] lists structural choices (distribution or integral_start).
bool structures_requested(const SynthesisConfig& c);

/// Every combination, distribution-major, in the lists' order; an empty list is the study's
/// own [controller] value.
std::vector<Structure> structures(const CampaignStudy& study, const SynthesisConfig& c);

/// The study with structure s in its [controller].
CampaignStudy study_with_structure(const CampaignStudy& study, const Structure& s);

/// One structure's synthesis.
struct StructureRun {
  Structure structure;
  bool certified = false;
  double objective = std::numeric_limits<double>::quiet_NaN(); ///< J of the run's last inner solution
  std::vector<double> y;
  int iterations = 0;
  long simulations = 0;
  /// The run's last adversary: the requirements it found violated and the largest normalised
  /// violation (<= 0 when certified), by which failing structures are ranked.
  int violated = 0;
  double violation = 0.0;
};

struct StructureSet {
  std::vector<StructureRun> runs; ///< structures() order
  /// The result: the certified run of least J (the first of equal ones); when none is
  /// certified, the one that fails least: fewest violated requirements, then the smallest
  /// largest violation, then least J.
  int chosen = -1;
  long simulations = 0;
  bool complete = false;
};

/// The index choose_structure picks (the rule above).
int choose_structure(const std::vector<StructureRun>& runs);

struct StructureOutcome {
  StructureSet set;
  /// The chosen structure's synthesis, its gains verified on the study's own campaign (and
  /// margins when certified); simulations: every run and the verification.
  SynthesisResult result;
};

using StructureCheckpoint = std::function<void(const StructureSet&, const SynthesisResult&)>;

/// The enumeration.  `resume`, when given, holds the runs of an interrupted one of the same
/// study: they are taken as they are (InputError when one is not the structure of its place);
/// the chosen run's synthesis is run again when it is not in memory (deterministic).  Throws
/// SearchInterrupted on a stop request.
StructureOutcome synthesize_structures(const CampaignStudy& study, const SynthesisConfig& c,
                                       const MarginConfig& mc, const SynthesisOptions& o,
                                       const StructureCheckpoint& checkpoint,
                                       const StructureSet* resume = nullptr);

/// The table of the runs for stdout / the report.
std::string structures_summary(const StructureSet& s);

} // namespace bipedmc::synthesis
