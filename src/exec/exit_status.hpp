// The exit statuses of bipedmc and the one mapping from the exception that ended a command
// to its status (README.md, "Exit statuses").  Every command reports through it
// (cli::report_error), so a new error type is classified here once.
#pragma once

#include <exception>

namespace bipedmc {

/// Exit statuses shared by every sub-command (128 + signal for a run stopped by SIGINT /
/// SIGTERM is computed by the commands from the signal).
enum ExitCode : int {
  kExitOk = 0,        ///< success
  kExitRunFailed = 1, ///< the run completed but a simulation failed or lost contact (recorded in the output)
  kExitBadInput = 2,  ///< bad command line or study file, a refusal; no output touched
  kExitIoError = 3,   ///< the output could not be written, or an untyped failure
  kExitInconclusive =
      4, ///< the yield requirement is neither met nor violated at its confidence (more samples)
};

/// kExitBadInput for UsageError, InputError (StudyError), RefusalError (OutputExists,
/// DesignRefused, CampaignRefused, CampaignMismatch, DesignError); kExitIoError for OutputError
/// and for anything else (std::invalid_argument, std::logic_error, HDF5 failures, non-standard
/// exceptions: an error nobody classified is not the user's input).  kExitOk for no exception.
int exit_status(const std::exception_ptr& error);

} // namespace bipedmc
