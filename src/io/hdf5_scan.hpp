// A full read of an HDF5 file, to find damage (issue #31, `bipedmc verify`): every group,
// every dataset read whole (block by block, so that memory does not grow with the file) and
// every attribute read, after a walk of the global heap collections that holds the attributes'
// text (no checksum there; a damaged one is a finding, and its attributes are not read).  In a checksummed
// file (H5File::checksummed) a damaged byte of metadata or of a dataset's data then fails its checksum and
// becomes a finding; in a file of the earliest format only what HDF5 cannot parse is found.
#pragma once

#include <string>
#include <vector>

#include "io/hdf5_file.hpp"

namespace bipedmc {

/// What scan_hdf5_file read and found.
struct H5Scan {
  bool checksummed = false; ///< the file's metadata carries checksums
  long groups = 0;          ///< groups read (the root included)
  long datasets = 0;        ///< datasets read whole
  long attributes = 0;      ///< attributes read
  /// Non-empty datasets whose data carries no checksum (every one in a file of the earliest format).
  long unchecked_datasets = 0;
  /// A global heap collection (the text of string attributes, no checksum) is damaged: its
  /// attributes were not read (HDF5 1.10.8 can crash reading them).
  bool heap_damaged = false;
  /// One line per object that could not be read: "/samples/status: <HDF5's reason>".
  std::vector<std::string> findings;
};

/// Reads every object of `file` (groups, datasets, attributes); an object that cannot be read
/// (a failed checksum, a header HDF5 cannot parse) is a finding and the scan goes on with the
/// others.  Throws only when the root group itself cannot be read.
H5Scan scan_hdf5_file(const H5File& file);

} // namespace bipedmc
