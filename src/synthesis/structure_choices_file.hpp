// The structural choices in the synthesis file (src/synthesis/README.md, "File"): /structures,
// one row per structure run, beside the chosen structure's synthesis at the root.
#pragma once

#include <string>

#include "config/campaign_study.hpp"
#include "io/hdf5_file.hpp"
#include "synthesis/structure_choices.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// Writes /structures under `root`: distribution and integral_start (indices into the names of
/// their attributes), certified, objective, y (P x n), iterations, simulations, violated,
/// violation; attributes chosen, complete, simulations.
void write_structures(H5Group& root, const StructureSet& s, std::size_t variables);

/// Reads the structure runs of a synthesis file of the same study (for --resume), every dataset
/// checked before it is used (the root as read_synthesis checks it): InputError naming the file
/// and the dataset.
StructureSet read_structures(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c);

} // namespace bipedmc::synthesis
