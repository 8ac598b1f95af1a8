// What a campaign is once its samples are done: the requirements of the study evaluated on every
// sample and stored (/requirements), then the worst-case search stored (/worst_case).  The one
// sequence `bipedmc campaign`, `bipedmc merge` and the Python module's campaign(out=...) run on a
// complete file (src/app/README.md), so that their files cannot differ.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "campaign/worst_case_result.hpp"
#include "requirements/requirements.hpp"

namespace bipedmc {

/// Loads the closed, complete campaign file `path`, evaluates its study's requirements
/// (evaluate_requirements, the samples streamed) and stores them as /requirements; nothing is
/// written when the study states none.
RequirementResults add_requirement_results(const std::string& path);

/// The search phase of a complete campaign file, as it ran.
struct SearchPhase {
  WorstCaseSearch search;
  double seconds = 0.0; ///< wall time of the phase
  /// Every simulation the phase ran: the corners, the samples that slipped or lost contact
  /// evaluated again with the contact held, and each run's.
  long simulations() const;
};

/// Runs the worst-case search of the complete, closed campaign file `file` and stores it
/// (add_worst_case_search).  Throws SearchInterrupted (nothing stored), CampaignRefused (a
/// sample pending), StudyError (the stored study does not parse), std::runtime_error.
SearchPhase run_search_phase(const std::string& file, int threads, bool progress);

/// The phases after the samples, and what they gave.
struct CampaignPhases {
  std::optional<RequirementResults> requirements; ///< when the study states [requirements]
  std::optional<SearchPhase> search;              ///< when the search ran in this call
  /// The yield verdict's exit status (0 pass, 1 fail, 4 inconclusive) or -1 (no yield target).
  int verdict_status() const;
};

/// The phases of the complete, closed campaign file `file`: the study's requirements (stored;
/// nothing when it states none), then, when `search` is true and the file holds no search yet,
/// the worst-case search (stored).  `threads` 0: all cores.  Throws what
/// add_requirement_results and run_search_phase throw; a SearchInterrupted leaves the
/// requirements stored and the samples kept.  `on_requirements`, when given, sees the stored
/// requirements before the search starts (the command line prints the verdict then).
CampaignPhases
run_campaign_phases(const std::string& file, bool search, int threads, bool progress,
                    const std::function<void(const RequirementResults&)>& on_requirements = nullptr);

} // namespace bipedmc
