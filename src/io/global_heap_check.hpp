// The global heap collections of an HDF5 file, checked for damage without HDF5 (issue #31).
//
// The global heap holds the text of variable-length strings (the string attributes of files
// written before bipedmc wrote them fixed-length) and carries no checksum.  HDF5 1.10.8 trusts
// the sizes it finds there (an assertion only) and copies a damaged object's size past its
// buffer: reading a variable-length attribute of a damaged collection can crash the process.
// Readers therefore walk the collections first (H5Object's string reader, once per open file,
// and `bipedmc verify`).
#pragma once

#include <string>
#include <vector>

namespace bipedmc {

/// Every global heap collection ("GCOL", version 1) of the file at `path`, walked object by
/// object as HDF5 walks it: each object must end inside its collection and the last exactly at
/// its end.  One finding per damaged collection ("global heap collection at byte N ...");
/// empty when none is damaged (or the file has none).  Reads the file in blocks of 8 MB.
std::vector<std::string> global_heap_damage(const std::string& path);

} // namespace bipedmc
