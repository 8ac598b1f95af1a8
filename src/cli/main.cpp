// bipedmc: robustness of the sliding mode control of a five-link biped in double support.
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "campaign/mpi_campaign.hpp"
#include "cli/commands.hpp"
#include "exec/build_info.hpp"

int main(int argc, char** argv) {
  // MPI only when started by an MPI launcher (mpirun, srun); finalised when main returns.
  const bipedmc::MpiSession mpi(argc, argv);
  CLI::App app{"bipedmc: closed-loop simulation and robustness campaigns of a five-link biped in the "
               "double support phase under sliding mode control"};
  app.set_version_flag("--version", bipedmc::version_text()); // version, ISA, commit, libraries
  app.require_subcommand(1);
  // A command-line error is one line, like every other bad input (exit status 2).
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("bipedmc: ") + e.what() + " (bipedmc --help lists the commands and options)\n";
  });
  const std::vector<std::pair<std::string, std::function<int()>>> commands = {
      {"simulate", bipedmc::cli::add_simulate_command(app)},
      {"campaign", bipedmc::cli::add_campaign_command(app)},
      {"merge", bipedmc::cli::add_merge_command(app)},
      {"search", bipedmc::cli::add_search_command(app)},
      {"report", bipedmc::cli::add_report_command(app)},
      {"compare", bipedmc::cli::add_compare_command(app)},
      {"tune", bipedmc::cli::add_tune_command(app)},
      {"design", bipedmc::cli::add_design_command(app)},
      {"sensitivity", bipedmc::cli::add_sensitivity_command(app)},
      {"rare", bipedmc::cli::add_rare_command(app)},
      {"margin", bipedmc::cli::add_margin_command(app)},
      {"synthesize", bipedmc::cli::add_synthesize_command(app)},
      {"schema", bipedmc::cli::add_schema_command(app)},
      {"verify", bipedmc::cli::add_verify_command(app)},
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e); // prints help/version (code 0) or the error
    return code == 0 ? bipedmc::cli::kExitOk : bipedmc::cli::kExitBadInput;
  }
  // Last resort: an exception a command did not report (a bug, bad_alloc) ends it with the
  // status exit_status() gives it and one line, never with std::terminate.
  try {
    for (CLI::App* sub : app.get_subcommands()) {
      for (const auto& [name, command] : commands) {
        if (sub->get_name() == name) return command();
      }
    }
  } catch (...) {
    return bipedmc::cli::report_error();
  }
  return bipedmc::cli::kExitBadInput;
}
