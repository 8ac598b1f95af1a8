// The build's identity as root attributes of an HDF5 output file: `version`, `commit`,
// `libraries` and `isa` (exec/build_info.hpp).  Every writer of the tool calls write_build_attributes; a
// resume or a merge reads the file's instruction set with recorded_isa.
#pragma once

#include <string>

namespace bipedmc {

class H5Group;

/// Writes the string attributes version (kBuildVersion), commit (build_commit()), libraries
/// (build_libraries()) and isa (kBuildIsa) on `root`.
void write_build_attributes(H5Group& root);

struct CampaignStudy;

/// The provenance header of every output file, written once here: tool ("bipedmc"), version,
/// commit, libraries, isa (this build's, or for a merged campaign the shards' `isa`), kind ("campaign",
/// "tune", "sensitivity"; none for a simulate file), study_name, study_text (the study verbatim) and
/// study_path.
void write_provenance(H5Group& root, const std::string& kind, const CampaignStudy& study,
                      const std::string& isa = "");

/// The attribute isa of `root`; kIsaOfUnrecordedFile ("generic") when the file has none (written
/// before the attribute existed).
std::string recorded_isa(const H5Group& root);

/// The reason a file of instruction set `file_isa` is not continued by a build of `build_isa`:
/// "PATH was computed by a bipedmc built for another instruction set (root attribute isa: ...):
/// its ROWS would not be bit-identical; VERB it with a BIPEDMC_ISA=... build or run the WORK
/// anew" (`rows`: "samples", "rows" or "worst-case search"; `verb`: "resume" or "search";
/// `work`: "campaign" or "sweep").
std::string another_isa_reason(const std::string& path, const std::string& file_isa,
                               const std::string& build_isa, const std::string& rows, const std::string& work,
                               const std::string& verb = "resume");

} // namespace bipedmc
