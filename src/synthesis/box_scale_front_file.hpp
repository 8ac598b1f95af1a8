// The box-scale front in the synthesis file (src/synthesis/README.md, "File"): /front, one row
// per point of the front, beside the chosen point's synthesis at the root.
#pragma once

#include <string>

#include "config/campaign_study.hpp"
#include "io/hdf5_file.hpp"
#include "synthesis/box_scale_front.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// Writes /front under `root`: k, bisection, certified, objective, y (P x n), iterations,
/// scenarios, simulations, binding, pareto; attributes chosen, complete, simulations and, when
/// they exist, k_certified and k_failed.
void write_front(H5Group& root, const BoxScaleFront& f, std::size_t variables);

/// Reads the front of a synthesis file of the same study (for --resume).  The root is checked as
/// read_synthesis checks it; every /front dataset's presence, shape and range is checked before
/// it is used: InputError naming the file and the dataset.
BoxScaleFront read_front(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c);

} // namespace bipedmc::synthesis
