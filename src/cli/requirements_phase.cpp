// The requirements phase of a complete campaign file (src/requirements/README.md): `campaign`
// and `merge` evaluate the study's [requirements] on every sample, store /requirements and print
// the verdict line, the same way.
#include <iostream>

#include "cli/commands.hpp"
#include "requirements/requirements.hpp"

namespace bipedmc::cli {

int run_requirements_phase(const std::string& file, int& verdict) {
  verdict = -1;
  try {
    const RequirementResults r = add_requirement_results(file);
    if (r.list.empty()) return kExitOk; // the study states none: nothing written, nothing said
    std::cout << verdict_line(r) << "\n";
    if (r.has_target) verdict = verdict_exit_status(r.verdict.verdict);
    return kExitOk;
  } catch (...) {
    return report_error("cannot evaluate the requirements of " + file + ": ");
  }
}

} // namespace bipedmc::cli
