// The adversary's search of the whole box at once (src/synthesis/README.md, "Adversary step"):
// the active parameters, the active initial-state errors and the varied implementation factors
// of [implementation_uncertainty] together.  The campaign's search moves the parameters alone
// (the initial state at the nominal plant is the margin's other axis), and neither moves the
// implementation factors: a worst case that needs a heavy robot, a late start and a slow
// controller at once is found only by a search of their product.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "campaign/point.hpp"
#include "config/campaign_study.hpp"
#include "requirements/requirements.hpp"

namespace bipedmc::synthesis {

/// One coordinate of the joint search: a sampled coordinate (index < kNumSampled, moved in
/// [lo, hi]) or implementation factor f (index kNumSampled + f, moved by its unit coordinate).
struct JointCoordinate {
  int index = 0;
  double lo = 0.0, hi = 0.0; ///< sampled coordinates: the box's bounds; factors: [0, 1]
};

/// The coordinates the joint search moves: every active parameter ([-E, E], [0, E] one-sided),
/// every active initial-state error ([-b, b]) and every varied factor.
std::vector<JointCoordinate> joint_coordinates(const UncertaintyConfig& box);

/// Whether the joint search adds anything to the campaign's: the box has varied
/// implementation factors, or both parameter and initial-state bounds.
bool joint_search_applies(const UncertaintyConfig& box);

/// The point of the box at the search's coordinates x (joint_coordinates order): the other
/// sampled coordinates 0, the other factors the study's (NaN), noise stream 0 of campaign.seed
/// (as the campaign's search evaluates the points it makes).
Point joint_point(const UncertaintyConfig& box, const std::vector<JointCoordinate>& coordinates,
                  const std::vector<double>& x);

struct JointSearch {
  std::vector<double> worst;      ///< per requirement: the largest normalised held violation found
  std::vector<Point> violators;   ///< distinct points found violating a requirement (its best, its first)
  std::vector<std::string> where; ///< per violator: "joint search of mu_required: 0.12 limits, ..."
  long evaluations = 0;
};

/// Per requirement, NLopt's DIRECT-L then BOBYQA (nlopt_maximise, `budget` simulations) of the
/// requirement's normalised violation with the contact held (scenario_constraints of `reqs` and
/// `scales`: failures at the penalty) over the joint coordinates of `sy.uncertainty`.  BOBYQA
/// starts from the better of DIRECT-L's optimum and `start` (its sampled values; the factors at
/// the middle of their ranges): the adversary passes the worst point of the parameter search,
/// so the joint search refines what the separate ones found.  The requirements run in parallel
/// on `threads`, each search serial: deterministic.  Throws SearchInterrupted on a stop request.
JointSearch joint_search(const CampaignStudy& sy, const std::vector<Requirement>& reqs,
                         const std::vector<double>& scales, const std::array<double, kNumSampled>& start,
                         int budget, int threads);

} // namespace bipedmc::synthesis
