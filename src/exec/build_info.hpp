// The build's identity, in one place: the version and the instruction set (BIPEDMC_ISA, the
// CMake option of the top CMakeLists.txt; README.md, "Instruction set").  Every output file
// records both as root attributes (io/build_attributes.hpp); a campaign file is resumed, and
// shards merged, only by builds of one instruction set, since another instruction set (FMA
// contraction, vector widths in the libraries) changes results at rounding level and
// bit-identity across the nodes of a cluster and across a resume is a property of the tool.
#pragma once

#include <string>

namespace bipedmc {

#ifndef BIPEDMC_VERSION
#define BIPEDMC_VERSION "unknown"
#endif
#ifndef BIPEDMC_ISA
#define BIPEDMC_ISA "generic"
#endif

/// The project version (CMake's PROJECT_VERSION).
inline constexpr char kBuildVersion[] = BIPEDMC_VERSION;
/// The instruction set this build was compiled for: "generic" (x86-64, the compiler's default)
/// or "x86-64-v3" (AVX2, FMA, BMI2: -march=x86-64-v3).
inline constexpr char kBuildIsa[] = BIPEDMC_ISA;
/// The instruction set of a file written before the attribute `isa` existed: every build was
/// generic then.
inline constexpr char kIsaOfUnrecordedFile[] = "generic";

/// The git commit the build was made from: 12 hex digits, with "-dirty" when the work tree had
/// changes to tracked files, or "unknown" (built outside a git work tree).  Refreshed at every
/// build (cmake/bipedmc_commit.cmake).
std::string build_commit();
/// The versions of the libraries the build was configured with, as CMake found them:
/// "Eigen 3.4.0, Boost 1.74.0, HDF5 1.10.8, NLopt 2.7.1, MPI 3.1 (Open MPI v4.1.4)", MPI only
/// when the build has MPI campaigns.
std::string build_libraries();
/// The text of `bipedmc --version`: "bipedmc VERSION (instruction set ISA)" (the first line,
/// unchanged since the flag exists), then "commit: ...", "libraries: ...".
std::string version_text();

} // namespace bipedmc
