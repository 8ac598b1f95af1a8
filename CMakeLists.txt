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
option(BIPEDMC_WITH_MPI "Build the MPI campaign driver when MPI is found" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)              # header-only: Odeint
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(toml11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)

# One library with the model, controller, reference, simulation and storage.
file(GLOB_RECURSE BIPEDMC_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/config/*.cpp
     ${PROJECT_SOURCE_DIR}/src/model/*.cpp
     ${PROJECT_SOURCE_DIR}/src/control/*.cpp
     ${PROJECT_SOURCE_DIR}/src/reference/*.cpp
     ${PROJECT_SOURCE_DIR}/src/sim/*.cpp
     ${PROJECT_SOURCE_DIR}/src/io/*.cpp
     ${PROJECT_SOURCE_DIR}/src/campaign/*.cpp
     ${PROJECT_SOURCE_DIR}/src/report/*.cpp
     ${PROJECT_SOURCE_DIR}/src/design/*.cpp
     ${PROJECT_SOURCE_DIR}/src/tune/*.cpp)
add_library(bipedmc_core STATIC ${BIPEDMC_SOURCES})
target_include_directories(bipedmc_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(bipedmc_core PUBLIC BIPEDMC_VERSION="${PROJECT_VERSION}")
target_link_libraries(bipedmc_core PUBLIC Eigen3::Eigen Boost::headers OpenMP::OpenMP_CXX HDF5::HDF5
                                          toml11::toml11 nlohmann_json::nlohmann_json)
target_compile_options(bipedmc_core PUBLIC -Wall -Wextra -Wpedantic)

# Optional: campaigns across MPI ranks (src/campaign/mpi_campaign.hpp).
if(BIPEDMC_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(BIPEDMC_WITH_MPI AND MPI_CXX_FOUND)
  target_link_libraries(bipedmc_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(bipedmc_core PUBLIC BIPEDMC_WITH_MPI=1)
  message(STATUS "bipedmc: MPI campaigns enabled (${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "bipedmc: MPI campaigns disabled")
endif()

# The command-line tool.
file(GLOB BIPEDMC_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(bipedmc ${BIPEDMC_CLI_SOURCES})
target_link_libraries(bipedmc PRIVATE bipedmc_core CLI11::CLI11)

if(BIPEDMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
