// Typed errors of bipedmc: what kind of failure ended a command, which decides its exit status
// (exec/exit_status.hpp, the one mapping, above this vocabulary; README.md, "Exit statuses").  Code that
// knows why it fails throws one of these (or a type derived from one); anything else that escapes a command —
// std::invalid_argument from deep code included — is an internal or I/O failure, never "bad
// input".  The errors of the layers derive from these: StudyError (io/study_file.hpp) is an
// InputError; CampaignRefused / CampaignMismatch (campaign/campaign_file.hpp), DesignError
// (control/lyapunov_design.hpp) and DesignRefused (design/gain_design.hpp) are RefusalErrors.
// Header-only and standard-library only, so that every layer, the Eigen-only model included,
// can throw them without linking anything.
#pragma once

#include <stdexcept>
#include <string>

namespace bipedmc {

/// The command line or a value of the study cannot be run, found when the run starts (an
/// option combination, a sample count a design cannot take).  Exit status 2; no output touched.
class UsageError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// An input file (campaign, shard, sweep) cannot be read or is not what the command needs.
/// Exit status 2; no output touched.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A refused operation: replacing a file without --force, a design that cannot be given.
/// Nothing was touched.  Exit status 2.
class RefusalError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// write_file_atomically without permission to replace: `path` exists.  what() is
/// "<path> exists: use --force to replace it" unless the thrower gives its own text.
class OutputExists : public RefusalError {
public:
  explicit OutputExists(const std::string& path)
      : OutputExists(path, path + " exists: use --force to replace it") {}
  OutputExists(const std::string& path, const std::string& what) : RefusalError(what), path_(path) {}
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

/// An output could not be written.  what() is "cannot write <path>: <reason>".  Exit status 3.
class OutputError : public std::runtime_error {
public:
  OutputError(const std::string& path, const std::string& reason)
      : std::runtime_error("cannot write " + path + ": " + reason), path_(path), reason_(reason) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

private:
  std::string path_, reason_;
};

} // namespace bipedmc
