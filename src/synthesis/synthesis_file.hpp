// The HDF5 file of `bipedmc synthesize` (src/synthesis/README.md, "File"): every candidate with
// its objective and constraint values, the scenario set with the origin of each point, each
// iteration's inner solution and adversary, and once complete the result and its verification.
// Written whole and atomically after every outer iteration (the checkpoint a --resume reads).
#pragma once

#include <functional>
#include <string>

#include "config/campaign_study.hpp"
#include "io/hdf5_file.hpp"
#include "synthesis/robust_synthesis.hpp"

namespace bipedmc::synthesis {

/// Writes `r` to `path` (write_file_atomically; `overwrite` replaces an existing file); `extra`,
/// when given, adds its groups to the root before the file is closed (the box-scale front).
void write_synthesis(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c,
                     const SynthesisResult& r, bool overwrite,
                     const std::function<void(H5Group&)>& extra = {});

/// Reads the state of a synthesis file of the same study (for --resume).  Every dataset is
/// checked before it is used: InputError naming the file and the dataset when it is not a
/// synthesis file, was written for another study text, or any shape or index is out of place.
SynthesisResult read_synthesis(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c);

} // namespace bipedmc::synthesis
