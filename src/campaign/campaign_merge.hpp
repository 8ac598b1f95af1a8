// Merging the files of a sharded campaign into one.
#pragma once

#include <string>
#include <vector>

namespace bipedmc {

struct MergeSummary {
  long samples = 0; ///< N
  long done = 0;    ///< samples done in the merged file
};

/// Writes `out` with every sample done in any of `inputs`, which must belong to the same
/// campaign (same study, seed, design and N: CampaignMismatch otherwise).  A sample done in
/// two inputs must have identical rows there.  Refuses to replace an existing `out` unless
/// `force` (CampaignRefused).  An input that cannot be read is an InputError.  The result equals,
/// dataset by dataset, a single run of the same campaign.
MergeSummary merge_campaigns(const std::string& out, const std::vector<std::string>& inputs, bool force);

} // namespace bipedmc
