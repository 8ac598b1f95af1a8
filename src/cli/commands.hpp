// Sub-commands of the bipedmc executable.  Each registers its options on the CLI11 app
// and returns the process exit status when run (see README.md, "Exit statuses" for the codes).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "config/study_config.hpp"
#include "exec/exit_status.hpp"

namespace bipedmc {
struct SearchPhase;
}

namespace bipedmc::cli {

// The exit statuses shared by every sub-command, and their mapping from exceptions, live in
// exec/exit_status.hpp; the commands name them as before.
using bipedmc::ExitCode;
using bipedmc::kExitBadInput;
using bipedmc::kExitIoError;
using bipedmc::kExitOk;
using bipedmc::kExitRunFailed;

/// Reads the study file at `path` into `study`; on a StudyError prints its one-line message
/// (file and key) and returns false, for the caller to exit with kExitBadInput.
bool load_study_or_report(const std::string& path, StudyConfig& study);

/// Call inside `catch (...)`: prints the exception being handled as one line,
/// "bipedmc: <context><what()>", and returns its exit status (exit_status(), the one mapping).
/// Every command reports the exception that ends it through here.
int report_error(const std::string& context = "");

/// report_error for a long run (campaign, tune): a refused file operation (CampaignRefused) is
/// printed as "refused: <what>", anything else as its what().  `study_path` is unused since
/// std::invalid_argument is no longer reported as an error of the study (typed UsageError and
/// StudyError carry the file themselves); kept for the callers.
int report_run_error(const std::string& study_path);

/// The worst-case search phase of the complete campaign file `file` (threads 0: all cores),
/// stored in it; prints one line (and, with `progress`, progress lines on stderr).  Returns 0, 2 (file not
/// complete, not a campaign), 3, or 128 + signal when SIGINT / SIGTERM stopped it (nothing stored).
int run_search_phase(const std::string& file, int threads, bool progress = true);

/// The search line of stdout: each objective's sampled and searched maximum, the simulations.
void print_search_line(const SearchPhase& phase);

/// Call inside `catch (...)` for an error of the search phase of `file`: prints it as one line
/// (interrupted, not complete, study does not parse, failed) and returns its exit status.
int report_phase_error(const std::string& file);

/// The phases of the complete campaign file `file` (app/campaign_pipeline.hpp): the study's
/// requirements (the verdict line printed once they are stored), then unless `search` is false
/// or the file holds one, the search (its line printed).  `verdict` receives the yield verdict's
/// exit status (0 pass, 1 fail, 4 inconclusive) or -1 (no yield target).  Returns 0, or the
/// status of the error it reported (2, 3, 128 + signal).
int run_campaign_phases(const std::string& file, bool search, int threads, bool progress, int& verdict);

/// Adds `simulate` to the app; the returned function runs it after parsing.
std::function<int()> add_simulate_command(CLI::App& app);
/// Adds `campaign`.
std::function<int()> add_campaign_command(CLI::App& app);
/// Adds `merge`.
std::function<int()> add_merge_command(CLI::App& app);
/// Adds `report`.
std::function<int()> add_report_command(CLI::App& app);
/// Adds `search`.
std::function<int()> add_search_command(CLI::App& app);
/// Adds `compare`.
std::function<int()> add_compare_command(CLI::App& app);
/// Adds `tune`.
std::function<int()> add_tune_command(CLI::App& app);
/// Adds `design`.
std::function<int()> add_design_command(CLI::App& app);
/// Adds `sensitivity`.
std::function<int()> add_sensitivity_command(CLI::App& app);
/// Adds `rare`.
std::function<int()> add_rare_command(CLI::App& app);

/// Adds `margin`.
std::function<int()> add_margin_command(CLI::App& app);

/// `bipedmc synthesize STUDY [--out FILE.h5] [--write-study OUT.toml] [--threads K] [--resume]
/// [--force] [--quiet]`: robust gain synthesis (src/synthesis/README.md).
std::function<int()> add_synthesize_command(CLI::App& app);

/// Adds `schema`.
std::function<int()> add_schema_command(CLI::App& app);

/// Adds `verify` (campaign/file_verification.hpp).
std::function<int()> add_verify_command(CLI::App& app);

} // namespace bipedmc::cli
