find_package(GTest REQUIRED)
include(GoogleTest)

# MPI tests launch the binary with the MPI launcher CMake found (empty: they skip).
if(BIPEDMC_WITH_MPI AND MPI_CXX_FOUND)
  add_compile_definitions(BIPEDMC_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# Tests of the physics core link the model library alone: it builds without HDF5, toml11,
# OpenMP or MPI (README, "Architecture").
set(BIPEDMC_MODEL_TESTS test_kinematics test_dynamics test_constrained_dynamics test_actuation)

# Precompiled headers (build time, issue #32): the headers most test files parse — GoogleTest,
# Eigen, the standard library's heaviest, the study, the simulation, the campaign — compiled once
# per build into an object library's header and reused by every test of its kind (REUSE_FROM:
# the same flags and definitions), instead of parsed again by each of the 48 test files.  A test
# file compiles the same with or without them (each includes what it uses).
set(BIPEDMC_TEST_DEFINITIONS BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BIPEDMC_BINARY="$<TARGET_FILE:bipedmc>")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/pch_stub.cpp "// the precompiled headers' own translation unit\n")
add_library(bipedmc_test_pch_model OBJECT ${CMAKE_CURRENT_BINARY_DIR}/pch_stub.cpp)
target_link_libraries(bipedmc_test_pch_model PRIVATE bipedmc_model GTest::gtest)
target_compile_definitions(bipedmc_test_pch_model PRIVATE ${BIPEDMC_TEST_DEFINITIONS})
bipedmc_pch(bipedmc_test_pch_model <gtest/gtest.h> <Eigen/Dense> <cmath> <vector> <string>
                          <algorithm> "${PROJECT_SOURCE_DIR}/src/model/dynamics.hpp"
                          "${PROJECT_SOURCE_DIR}/src/model/kinematics.hpp")
add_library(bipedmc_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/pch_stub.cpp)
target_link_libraries(bipedmc_test_pch PRIVATE bipedmc_core GTest::gtest)
target_compile_definitions(bipedmc_test_pch PRIVATE ${BIPEDMC_TEST_DEFINITIONS})
bipedmc_pch(bipedmc_test_pch <gtest/gtest.h> <Eigen/Dense> <nlohmann/json.hpp> <cmath>
                          <vector> <string> <algorithm> <filesystem> <fstream> <map> <random> <regex> <sstream>
                          "${PROJECT_SOURCE_DIR}/src/io/study_file.hpp" "${PROJECT_SOURCE_DIR}/src/io/hdf5_file.hpp"
                          "${PROJECT_SOURCE_DIR}/src/sim/simulate.hpp"
                          "${PROJECT_SOURCE_DIR}/src/campaign/sample_evaluation.hpp"
                          "${PROJECT_SOURCE_DIR}/src/campaign/campaign_data.hpp")

# One executable per tests/test_*.cpp, every TEST registered with ctest.
file(GLOB BIPEDMC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(test_source ${BIPEDMC_TEST_SOURCES})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  if(test_name IN_LIST BIPEDMC_MODEL_TESTS)
    target_link_libraries(${test_name} PRIVATE bipedmc_model GTest::gtest_main)
    if(BIPEDMC_PCH)
      target_precompile_headers(${test_name} REUSE_FROM bipedmc_test_pch_model)
    endif()
  else()
    target_link_libraries(${test_name} PRIVATE bipedmc_core GTest::gtest_main)
    if(BIPEDMC_PCH)
      target_precompile_headers(${test_name} REUSE_FROM bipedmc_test_pch)
    endif()
  endif()
  target_compile_definitions(${test_name} PRIVATE ${BIPEDMC_TEST_DEFINITIONS})
  add_dependencies(${test_name} bipedmc)
  gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60)
endforeach()
# Four lanes (sim/lanes.hpp's D4) tested in the generic build too: GCC's note that a 32-byte
# vector is passed in memory without AVX concerns no ABI here (inline functions of one build).
target_compile_options(test_lanes PRIVATE -Wno-psabi)

# The layer table (README.md, "Architecture"): no #include goes up it.
add_test(NAME layers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/.ci/check-layers.py ${PROJECT_SOURCE_DIR}/src)

# The Python analysis scripts on real output (Debian's /usr/bin/python3 with h5py, matplotlib).
add_test(NAME analysis_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/analysis_smoke.sh $<TARGET_FILE:bipedmc> ${PROJECT_SOURCE_DIR})
set_tests_properties(analysis_smoke PROPERTIES TIMEOUT 300)
add_subdirectory(tools)
add_subdirectory(bench)

# Study-file fuzzer (tests/tools/fuzz_studies.py): BIPEDMC_FUZZ_SECONDS of mutants of
# studies/*.toml through simulate and a tiny campaign, seed printed; failing mutants saved in the
# build tree.  Every class of failure fails the test (NaN stored, timeout, crash, status outside
# {0, 1, 2, 4}, a tmp file left, an existing file changed).
set(BIPEDMC_FUZZ_SECONDS 40 CACHE STRING "Seconds of mutants the fuzz_studies test runs")
add_test(NAME fuzz_studies
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/fuzz_studies.py
                 --bin $<TARGET_FILE:bipedmc> --studies ${PROJECT_SOURCE_DIR}/studies
                 --budget ${BIPEDMC_FUZZ_SECONDS} --timeout 20 --save ${CMAKE_CURRENT_BINARY_DIR}/fuzz_failures)
set_tests_properties(fuzz_studies PROPERTIES TIMEOUT 150)

# Installation (issue #30): the already-built tree installed into a temporary prefix and used by a
# project of its own (tests/install_consumer, find_package(bipedmc)) and by Debian's python3; and
# the Debian packages built by CPack, checked by lintian, extracted and run.  Neither rebuilds
# anything (cpack's preinstall step finds the tree built; run them after a full build).
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                              $<BOOL:$<TARGET_EXISTS:bipedmc_python>>)
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 300)
add_test(NAME deb_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deb_package PROPERTIES LABELS package TIMEOUT 300)
# The HTML report in a real browser (headless Chromium): no network, no console error, every table
# and figure present and non-empty (tests/html_report_test.sh).
add_test(NAME html_report_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/html_report_test.sh $<TARGET_FILE:bipedmc> ${PROJECT_SOURCE_DIR})
set_tests_properties(html_report_browser PROPERTIES LABELS browser TIMEOUT 240)
# File fuzzer (issue #31, tests/tools/fuzz_files.py): BIPEDMC_FILE_FUZZ_SECONDS of damaged
# campaign, simulation and tune files (byte flips, truncations, deleted datasets and attributes, wrong
# types and shapes, out-of-range codes and indices) through every reading command and, when it
# is built, the Python module; seed printed, mutants caught logged by kind, failing mutants saved
# in the build tree.  Fails on a signal, a timeout, an unknown status, a refusal of more than one
# line, or an out-of-range or misshapen per-sample dataset that verify does not find.
set(BIPEDMC_FILE_FUZZ_SECONDS 25 CACHE STRING "Seconds of mutants the fuzz_files test runs")
set(BIPEDMC_FILE_FUZZ_PYTHON "")
if(BIPEDMC_PYTHON)
  set(BIPEDMC_FILE_FUZZ_PYTHON --python ${PROJECT_BINARY_DIR}/python)
endif()
add_test(NAME fuzz_files
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/fuzz_files.py
                 --bin $<TARGET_FILE:bipedmc> --studies ${PROJECT_SOURCE_DIR}/studies
                 --budget ${BIPEDMC_FILE_FUZZ_SECONDS} --save ${CMAKE_CURRENT_BINARY_DIR}/fuzz_file_failures
                 ${BIPEDMC_FILE_FUZZ_PYTHON})
set_tests_properties(fuzz_files PROPERTIES TIMEOUT 150)
