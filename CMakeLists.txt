cmake_minimum_required(VERSION 3.20)
project(bipedmc VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BIPEDMC_BUILD_TESTS "Build the GoogleTest suite" ON)
# The measurement tools of results/ (tests/tools, tests/bench: work precision, SUNDIALS): not
# tests; OFF leaves them out of `all` (a --target still builds them).  .ci/run's second build.
option(BIPEDMC_BUILD_TOOLS "Build the measurement tools with everything else" ON)
option(BIPEDMC_WITH_MPI "Build the MPI campaign driver when MPI is found" ON)
option(BIPEDMC_PYTHON "Build the Python module bipedmc (src/python) when pybind11 is found" ON)

# The Python module (src/python/README.md); it compiles the static layers as
# position-independent code, since it links them into a shared object.
if(BIPEDMC_PYTHON)
  # Debian's interpreter (the one python3-numpy, -pandas, -pytest belong to), not the first on PATH.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    message(STATUS "bipedmc: Python module enabled (${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
  else()
    set(BIPEDMC_PYTHON OFF)
    message(STATUS "bipedmc: Python module disabled (pybind11 or the Python headers not found)")
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)              # header-only: Odeint
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(toml11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(NLopt REQUIRED)                   # the worst-case search (libnlopt-dev): NLopt::nlopt
find_package(PkgConfig REQUIRED)
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef) # vectorised tanh, sincos (libsleef-dev): sim/lanes.hpp

# Warnings, the version and the instruction set, for every target of the project.
add_library(bipedmc_options INTERFACE)
target_compile_options(bipedmc_options INTERFACE "$<BUILD_INTERFACE:-Wall;-Wextra;-Wpedantic>") # not a consumer's
target_compile_definitions(bipedmc_options INTERFACE BIPEDMC_VERSION="${PROJECT_VERSION}")

# The instruction set, a build option and never -march=native, so that every node of a cluster
# runs the same instructions and computes the same bits (README, "Instruction set").  Recorded
# as the root attribute `isa` of every output file (src/exec/build_info.hpp); a campaign file is
# resumed, and shards merged, only by builds of one instruction set.  x86-64-v3 (AVX2, FMA,
# BMI2; Haswell and later) also lets GCC contract a*b+c into one fused multiply-add
# (GCC defaults to -ffp-contract=fast for C++, -std=c++17 included): results differ from generic
# at rounding level.
set(BIPEDMC_ISA generic CACHE STRING "Instruction set of the build: generic (x86-64) or x86-64-v3")
set_property(CACHE BIPEDMC_ISA PROPERTY STRINGS generic x86-64-v3)
if(BIPEDMC_ISA STREQUAL "x86-64-v3")
  target_compile_options(bipedmc_options INTERFACE -march=x86-64-v3)
elseif(NOT BIPEDMC_ISA STREQUAL "generic")
  message(FATAL_ERROR "BIPEDMC_ISA is '${BIPEDMC_ISA}': it must be generic or x86-64-v3 "
                      "(-march=native is not offered: the nodes of a cluster must compute the same bits)")
endif()
target_compile_definitions(bipedmc_options INTERFACE BIPEDMC_ISA="${BIPEDMC_ISA}")
message(STATUS "bipedmc: instruction set ${BIPEDMC_ISA}")

include(GNUInstallDirs)
target_include_directories(bipedmc_options INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/bipedmc>)

# One static library per layer, each linking only what it uses (README, "Architecture"):
#   bipedmc_model     model/, control/, reference/: the biped, the controller, the reference (Eigen)
#   bipedmc_sim       sim/: closed loop and integration (Boost.Odeint, SLEEF)
#   bipedmc_uq        uq/: sampling designs and statistics (Boost.Random, Boost.Math)
#   bipedmc_exec      exec/: parallel sample loop, atomic files, typed errors, stop signal (OpenMP)
#   bipedmc_io        io/, config/: study files (toml11) and HDF5 files
#   bipedmc_campaign  campaign/: execution, store, merge, worst-case search (OpenMP, MPI when found)
#   bipedmc_requirements requirements/: the study's requirements evaluated on campaign data
#   bipedmc_report    report/: campaign data, analysis, renderers, compare (nlohmann_json)
#   bipedmc_design, bipedmc_tune: the commands built on campaigns
#   bipedmc_margin    margin/: robustness margins (bisection on the box scale, one at a time)
#   bipedmc_app       app/: the application's pipelines (campaign phases, replay), the one
#                     definition the command line and the Python module call
# Module configuration headers (*_config.hpp) are header-only, so every layer may name
# the settings of the layers above it without linking them.
# Precompiled headers (build time only, issue #32; results/build_time.md): where a target's files
# share heavy headers (the tests: GoogleTest, Eigen, the study and campaign; the command line:
# CLI11; the physics core: Eigen; the campaign layer), they are parsed once per target instead of
# once per file.  Only where the measured CPU time fell by more than the header's own compile
# (results/build_time.md).  A file compiles the same with or without them: each includes what
# it uses, and the header only comes first.  OFF: none.
option(BIPEDMC_PCH "Precompile the headers each layer's files share" ON)
function(bipedmc_pch target)
  if(BIPEDMC_PCH)
    target_precompile_headers(${target} PRIVATE ${ARGN})
  endif()
endfunction()

function(bipedmc_layer name)
  set(sources)
  foreach(dir ${ARGN})
    file(GLOB dir_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${dir}/*.cpp)
    list(APPEND sources ${dir_sources})
  endforeach()
  add_library(${name} STATIC ${sources})
  target_link_libraries(${name} PUBLIC bipedmc_options)
endfunction()

bipedmc_layer(bipedmc_model model control reference)
target_link_libraries(bipedmc_model PUBLIC Eigen3::Eigen)
bipedmc_pch(bipedmc_model <Eigen/Dense> <array> <cmath> <string> <vector>)

bipedmc_layer(bipedmc_sim sim)
target_link_libraries(bipedmc_sim PUBLIC bipedmc_model Boost::headers # integrate_on_grid.hpp is a template
                                         PkgConfig::SLEEF)               # lanes.hpp is inline
# The lanes are IEEE operation by operation, whatever the optimiser sees: no a*b + c contracted
# into a fused multiply-add (x86-64-v3), so that four lanes and two compute the same bits
# (src/sim/fused_closed_loop.md, section 6).  No effect on generic code, which has no FMA.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/sim/fused_closed_loop_batch.cpp PROPERTIES COMPILE_OPTIONS
                                                                                            -ffp-contract=off)
# The lanes' file keeps its own flags: no precompiled header compiled with others.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/sim/fused_closed_loop_batch.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

bipedmc_layer(bipedmc_uq uq)
target_link_libraries(bipedmc_uq PUBLIC bipedmc_model PRIVATE Boost::headers)

bipedmc_layer(bipedmc_exec exec)
target_link_libraries(bipedmc_exec PUBLIC OpenMP::OpenMP_CXX)
# The build's commit and library versions (exec/build_info.hpp: `bipedmc --version`, the root
# attributes commit and libraries of every output file).  The commit header is refreshed at every
# build and rewritten only when the commit changes; the versions' header (below, once MPI is
# known) at configure time.
add_custom_target(bipedmc_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${PROJECT_BINARY_DIR}/generated/bipedmc_commit.hpp
          -P ${PROJECT_SOURCE_DIR}/cmake/bipedmc_commit.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/bipedmc_commit.hpp)
add_dependencies(bipedmc_exec bipedmc_commit)
target_include_directories(bipedmc_exec PRIVATE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)

bipedmc_layer(bipedmc_io io config)
target_link_libraries(bipedmc_io PUBLIC bipedmc_sim bipedmc_uq bipedmc_exec HDF5::HDF5 PRIVATE toml11::toml11)

bipedmc_layer(bipedmc_campaign campaign)
target_link_libraries(bipedmc_campaign PUBLIC bipedmc_io bipedmc_sim bipedmc_uq OpenMP::OpenMP_CXX
                                              nlohmann_json::nlohmann_json PRIVATE NLopt::nlopt)
bipedmc_pch(bipedmc_campaign "${PROJECT_SOURCE_DIR}/src/campaign/campaign_data.hpp" "${PROJECT_SOURCE_DIR}/src/campaign/sample_evaluation.hpp")

bipedmc_layer(bipedmc_requirements requirements)
target_link_libraries(bipedmc_requirements PUBLIC bipedmc_campaign)

bipedmc_layer(bipedmc_design design)
target_link_libraries(bipedmc_design PUBLIC bipedmc_campaign PRIVATE OpenMP::OpenMP_CXX)

bipedmc_layer(bipedmc_tune tune)
target_link_libraries(bipedmc_tune PUBLIC bipedmc_requirements bipedmc_campaign PRIVATE OpenMP::OpenMP_CXX)

bipedmc_layer(bipedmc_margin margin)
target_link_libraries(bipedmc_margin PUBLIC bipedmc_requirements bipedmc_campaign PRIVATE OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)

bipedmc_layer(bipedmc_synthesis synthesis)
target_link_libraries(bipedmc_synthesis PUBLIC bipedmc_margin bipedmc_requirements bipedmc_campaign PRIVATE NLopt::nlopt
                                               OpenMP::OpenMP_CXX)

bipedmc_layer(bipedmc_report report)
target_link_libraries(bipedmc_report PUBLIC bipedmc_requirements bipedmc_campaign nlohmann_json::nlohmann_json)

bipedmc_layer(bipedmc_app app)
target_link_libraries(bipedmc_app PUBLIC bipedmc_report bipedmc_synthesis bipedmc_margin bipedmc_design bipedmc_tune bipedmc_requirements
                                         bipedmc_campaign)

# Everything, for the command line and the tests that exercise several layers.
add_library(bipedmc_core INTERFACE)
target_link_libraries(bipedmc_core INTERFACE bipedmc_app bipedmc_report bipedmc_synthesis bipedmc_margin bipedmc_design bipedmc_tune bipedmc_campaign bipedmc_io
                                             nlohmann_json::nlohmann_json)

# Optional: campaigns across MPI ranks (src/campaign/mpi_campaign.hpp).
if(BIPEDMC_WITH_MPI)
  set(MPI_DETERMINE_LIBRARY_VERSION TRUE) # MPI_CXX_LIBRARY_VERSION_STRING, for `bipedmc --version`
  find_package(MPI COMPONENTS CXX)
endif()
if(BIPEDMC_WITH_MPI AND MPI_CXX_FOUND)
  target_link_libraries(bipedmc_campaign PUBLIC MPI::MPI_CXX)
  target_compile_definitions(bipedmc_campaign PUBLIC BIPEDMC_WITH_MPI=1)
  message(STATUS "bipedmc: MPI campaigns enabled (${MPIEXEC_EXECUTABLE})")
  # "3.1 (Open MPI v4.1.4)": the standard, and the library's name and version (its first words).
  string(REGEX MATCH "^[^,]*" BIPEDMC_MPI_LIBRARY "${MPI_CXX_LIBRARY_VERSION_STRING}")
  set(BIPEDMC_MPI_TEXT ", MPI ${MPI_CXX_VERSION} (${BIPEDMC_MPI_LIBRARY})")
else()
  message(STATUS "bipedmc: MPI campaigns disabled")
endif()
# The library versions as CMake found them (exec/build_info.cpp); rewritten only when they change.
set(BIPEDMC_BOOST_VERSION ${Boost_VERSION_STRING})
if(NOT BIPEDMC_BOOST_VERSION)
  set(BIPEDMC_BOOST_VERSION ${Boost_VERSION})
endif()
set(BIPEDMC_LIBRARIES_TEXT "Eigen ${Eigen3_VERSION}, Boost ${BIPEDMC_BOOST_VERSION}, HDF5 ${HDF5_VERSION}, NLopt ${NLopt_VERSION}${BIPEDMC_MPI_TEXT}")
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/bipedmc_libraries.hpp
     CONTENT "// Generated by CMakeLists.txt at configure time: do not edit.\n#define BIPEDMC_LIBRARIES \"@BIPEDMC_LIBRARIES_TEXT@\"\n" @ONLY)

# The command-line tool.
file(GLOB BIPEDMC_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(bipedmc ${BIPEDMC_CLI_SOURCES})
target_link_libraries(bipedmc PRIVATE bipedmc_core CLI11::CLI11)
bipedmc_pch(bipedmc <CLI/CLI.hpp> <nlohmann/json.hpp> <filesystem> <iostream> "${PROJECT_SOURCE_DIR}/src/config/study_config.hpp"
            "${PROJECT_SOURCE_DIR}/src/campaign/campaign_data.hpp")

if(BIPEDMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(BIPEDMC_PYTHON)
  add_subdirectory(src/python)
endif()

# Installation and the Debian packages (cmake/install.cmake, README "Installing").
include(cmake/install.cmake)
