// The build's identity as root attributes of an HDF5 output file: `version` and `isa`
// (exec/build_info.hpp).  Every writer of the tool calls write_build_attributes; a resume or a
// merge reads the file's instruction set with recorded_isa.
#pragma once

#include <string>

namespace bipedmc {

class H5Group;

/// Writes the string attributes version (kBuildVersion) and isa (kBuildIsa) on `root`.
void write_build_attributes(H5Group& root);

/// The attribute isa of `root`; kIsaOfUnrecordedFile ("generic") when the file has none (written
/// before the attribute existed).
std::string recorded_isa(const H5Group& root);

} // namespace bipedmc
