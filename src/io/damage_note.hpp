// The note a reader prints for a file that cannot be checked for damage (issue #31).
#pragma once

#include "io/hdf5_file.hpp"

namespace bipedmc {

/// Says once per file and process, on stderr, that `file` is of the earliest HDF5 format and
/// cannot be checked for damage ("bipedmc: note: <path> is of the earliest HDF5 format ...",
/// H5File::damage_note); nothing for a checksummed file.  Every reader of a bipedmc file calls
/// it right after its open (campaign, tune and synthesis files, Python's load of a simulate file).
void note_damage_unchecked(const H5File& file);

} // namespace bipedmc
