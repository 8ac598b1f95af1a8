// HDF5 file of a tune sweep (layout in src/tune/README.md, "Sweep file").
//
// Written in one go to a temporary file beside FILE, closed, synced and renamed onto FILE
// (write_file_atomically, exec/atomic_file.hpp): a crash or a signal never leaves a
// half-written sweep under FILE.  An interrupted run writes the pairs it
// finished (the others with status -1) and complete = 0; `--resume` reads them back.
#pragma once

#include <string>

#include "config/campaign_study.hpp"
#include "tune/tune_config.hpp"
#include "tune/tune_sweep.hpp"

namespace bipedmc {

/// Writes `sweep` of `study` to `path` atomically; on failure removes the temporary file, leaves
/// an existing `path` untouched and rethrows (std::runtime_error naming the file).
void write_tune_file(const std::string& path, const CampaignStudy& study, const TuneConfig& tune,
                     const TuneSweep& sweep);

/// Fills the computed rows of a planned `sweep` from the sweep file at `path`.  Throws
/// CampaignRefused when there is no such file and CampaignMismatch when it is not a tune file of
/// this study text, gain sets and samples.
void read_tune_rows(const std::string& path, const CampaignStudy& study, TuneSweep& sweep);

} // namespace bipedmc
