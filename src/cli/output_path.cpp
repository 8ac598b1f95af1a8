#include "cli/output_path.hpp"

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "base/errors.hpp"

namespace bipedmc::cli {

void check_output_path(const std::string& option, const std::string& path, Replace replace) {
  if (path.empty()) return;
  namespace fs = std::filesystem;
  const std::string where = option.empty() ? path : option + " " + path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw RefusalError(where + ": is a directory, not a file");
  const fs::path parent = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
  if (!fs::is_directory(parent, ec))
    throw RefusalError(where + ": directory " + parent.string() + " does not exist");
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw RefusalError(where + ": directory " + parent.string() + " is not writable");
  if (replace == Replace::kNeedsForce && fs::exists(path, ec))
    throw RefusalError(where + ": exists; use --force to replace it");
}

} // namespace bipedmc::cli
