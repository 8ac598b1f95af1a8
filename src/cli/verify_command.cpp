// bipedmc verify FILE: checksums and internal consistency of a bipedmc HDF5 file
// (campaign/file_verification.hpp).  Exit 0 sound, 1 with the findings listed, 2 unreadable.
#include <iostream>
#include <memory>

#include "campaign/file_verification.hpp"
#include "cli/commands.hpp"

namespace bipedmc::cli {

std::function<int()> add_verify_command(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "verify", "Check a bipedmc HDF5 file for damage: every checksum, and its internal consistency");
  sub->add_option("file", *file, "HDF5 file of bipedmc (campaign, shard, simulate, tune, ...)")->required();
  return [file]() -> int {
    try {
      const FileVerification v = verify_file(*file);
      for (const std::string& note : v.notes)
        std::cerr << "bipedmc: note: " << *file << ": " << note << "\n";
      const std::string what = v.kind.empty() ? std::string("file") : v.kind + " file";
      std::cout << "verify          " << *file << " (" << what << ", " << v.scan.datasets << " datasets, "
                << v.scan.attributes << " attributes read" << (v.scan.checksummed ? ", checksummed" : "")
                << "): " << (v.sound() ? "sound" : std::to_string(v.findings.size()) + " findings") << "\n";
      for (const std::string& f : v.findings)
        std::cout << "finding         " << f << "\n";
      return v.sound() ? kExitOk : kExitRunFailed;
    } catch (...) {
      return report_error("cannot verify: ");
    }
  };
}

} // namespace bipedmc::cli
