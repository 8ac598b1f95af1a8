// Sub-commands of the bipedmc executable.  Each registers its options on the CLI11 app
// and returns the process exit status when run (see README.md, "Exit statuses" for the codes).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "config/study_config.hpp"

namespace bipedmc::cli {

/// Exit statuses shared by every sub-command.
enum ExitCode : int {
  kExitOk = 0,        ///< success
  kExitRunFailed = 1, ///< the run completed but a simulation failed or lost contact (recorded in the output)
  kExitBadInput = 2,  ///< bad command line or study file; no output touched
  kExitIoError = 3,   ///< the output could not be written
};

/// Reads the study file at `path` into `study`; on a StudyError prints its one-line message
/// (file and key) and returns false, for the caller to exit with kExitBadInput.
bool load_study_or_report(const std::string& path, StudyConfig& study);

/// Call inside `catch (...)` around a long run (campaign, tune): prints the exception being
/// handled as one line and returns its exit status: 2 for a study error, a refused file
/// operation (CampaignRefused) or an invalid value of the study at `study_path`, 3 otherwise.
int report_run_error(const std::string& study_path);

/// Adds `simulate` to the app; the returned function runs it after parsing.
std::function<int()> add_simulate_command(CLI::App& app);
/// Adds `campaign`.
std::function<int()> add_campaign_command(CLI::App& app);
/// Adds `merge`.
std::function<int()> add_merge_command(CLI::App& app);
/// Adds `report`.
std::function<int()> add_report_command(CLI::App& app);
/// Adds `compare`.
std::function<int()> add_compare_command(CLI::App& app);
/// Adds `tune`.
std::function<int()> add_tune_command(CLI::App& app);
/// Adds `design`.
std::function<int()> add_design_command(CLI::App& app);

/// Adds `schema`.
std::function<int()> add_schema_command(CLI::App& app);

} // namespace bipedmc::cli
