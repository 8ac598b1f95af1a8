#include "io/build_attributes.hpp"

#include "exec/build_info.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {

void write_build_attributes(H5Group& root) {
  root.write_string_attribute("version", kBuildVersion);
  root.write_string_attribute("isa", kBuildIsa);
}

std::string recorded_isa(const H5Group& root) {
  return root.has_attribute("isa") ? root.read_string_attribute("isa") : std::string(kIsaOfUnrecordedFile);
}

} // namespace bipedmc
