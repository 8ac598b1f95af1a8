// What the sub-commands share in reporting bad input and failed runs (src/cli/commands.hpp).
// The status of an exception is decided by exit_status() (exec/exit_status.hpp) alone; this
// file only prints.
#include <exception>
#include <iostream>
#include <new>
#include <stdexcept>

#include "campaign/campaign_file.hpp"
#include "cli/commands.hpp"
#include "config/study_equality.hpp"
#include "io/study_file.hpp"

namespace bipedmc::cli {

bool load_study_or_report(const std::string& path, StudyConfig& study) {
  try {
    study = load_study(path);
    // A wrong or empty file (a BOM, comments only) would otherwise run a "result" silently.
    if (setting_differences(study, StudyConfig()).empty())
      std::cerr << "bipedmc: note: " << path
                << " sets no setting: every section runs its defaults (bipedmc schema lists them)\n";
    return true;
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return false;
  }
}

int report_error(const std::string& context) {
  const std::exception_ptr error = std::current_exception();
  try {
    std::rethrow_exception(error);
  } catch (const std::bad_alloc&) {
    std::cerr
        << "bipedmc: " << context
        << "out of memory (std::bad_alloc): fewer output rows (integrator.dt_output), samples or threads, or "
           "a larger memory limit\n";
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: " << context << e.what() << "\n";
  } catch (...) {
    std::cerr << "bipedmc: " << context << "unknown exception\n";
  }
  return exit_status(error);
}

int report_run_error(const std::string& /*study_path*/) {
  try {
    throw;
  } catch (const CampaignRefused&) {
    return report_error("refused: ");
  } catch (...) {
    return report_error();
  }
}

} // namespace bipedmc::cli
