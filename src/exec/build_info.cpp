#include "exec/build_info.hpp"

#include "bipedmc_commit.hpp" // generated in the build tree (cmake/bipedmc_commit.cmake)

#include "bipedmc_libraries.hpp" // generated at configure time (CMakeLists.txt)

namespace bipedmc {

std::string build_commit() {
  return BIPEDMC_COMMIT;
}

std::string build_libraries() {
  return BIPEDMC_LIBRARIES;
}

std::string version_text() {
  return std::string("bipedmc ") + kBuildVersion + " (instruction set " + kBuildIsa +
         ")\ncommit: " + build_commit() + "\nlibraries: " + build_libraries();
}

} // namespace bipedmc
