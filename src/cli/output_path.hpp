// The one check of an output path, made before any work starts, so that a campaign of an hour
// does not end in "could not be written" (or a FILE.tmp left beside a directory).
#pragma once

#include <string>

namespace bipedmc::cli {

/// Whether an existing file at the path may be replaced.
enum class Replace {
  kAllowed,    ///< the command replaces it (simulate, report, or the caller decides: campaign)
  kNeedsForce, ///< replacing it needs --force, which was not given
  kForced,     ///< --force was given
};

/// Throws RefusalError (exit status 2) with one line "OPTION PATH: reason" when `path` is a
/// directory, its directory does not exist or is not writable, or it exists and `replace`
/// is kNeedsForce.  An empty path (option not given) passes.
void check_output_path(const std::string& option, const std::string& path,
                       Replace replace = Replace::kAllowed);

/// kForced when `force`, else kNeedsForce.
inline Replace replace_if(bool force) {
  return force ? Replace::kForced : Replace::kNeedsForce;
}

} // namespace bipedmc::cli
