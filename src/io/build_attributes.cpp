#include "io/build_attributes.hpp"

#include "config/campaign_study.hpp"

#include "exec/build_info.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {

void write_build_attributes(H5Group& root) {
  root.write_string_attribute("version", kBuildVersion);
  root.write_string_attribute("commit", build_commit());
  root.write_string_attribute("libraries", build_libraries());
  root.write_string_attribute("isa", kBuildIsa);
}

void write_provenance(H5Group& root, const std::string& kind, const CampaignStudy& study,
                      const std::string& isa) {
  root.write_string_attribute("tool", "bipedmc");
  root.write_string_attribute("version", kBuildVersion);
  root.write_string_attribute("commit", build_commit());
  root.write_string_attribute("libraries", build_libraries());
  root.write_string_attribute("isa", isa.empty() ? std::string(kBuildIsa) : isa);
  if (!kind.empty()) root.write_string_attribute("kind", kind);
  root.write_string_attribute("study_name", study.name);
  root.write_string_attribute("study_text", study.source_text);
  root.write_string_attribute("study_path", study.source_path);
}

std::string recorded_isa(const H5Group& root) {
  return root.has_attribute("isa") ? root.read_string_attribute("isa") : std::string(kIsaOfUnrecordedFile);
}

std::string another_isa_reason(const std::string& path, const std::string& file_isa,
                               const std::string& build_isa, const std::string& rows, const std::string& work,
                               const std::string& verb) {
  return path +
         " was computed by a bipedmc built for another instruction set (root attribute isa: " + file_isa +
         " in the file, " + build_isa + " in this build): its " + rows + " would not be bit-identical; " +
         verb + " it with a BIPEDMC_ISA=" + file_isa + " build or run the " + work + " anew";
}

} // namespace bipedmc
