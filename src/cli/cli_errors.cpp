// What the sub-commands share in reporting bad input and failed runs (src/cli/commands.hpp).
#include <exception>
#include <iostream>
#include <stdexcept>

#include "campaign/campaign_file.hpp"
#include "cli/commands.hpp"
#include "io/study_file.hpp"

namespace bipedmc::cli {

bool load_study_or_report(const std::string& path, StudyConfig& study) {
  try {
    study = load_study(path);
    return true;
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return false;
  }
}

int report_run_error(const std::string& study_path) {
  try {
    throw;
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const CampaignRefused& e) {
    std::cerr << "bipedmc: refused: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "bipedmc: " << study_path << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return kExitIoError;
  }
}

} // namespace bipedmc::cli
