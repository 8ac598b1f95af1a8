#include "exec/errors.hpp"

namespace bipedmc {

OutputExists::OutputExists(const std::string& path)
    : OutputExists(path, path + " exists: use --force to replace it") {}

OutputExists::OutputExists(const std::string& path, const std::string& what)
    : RefusalError(what), path_(path) {}

OutputError::OutputError(const std::string& path, const std::string& reason)
    : std::runtime_error("cannot write " + path + ": " + reason), path_(path), reason_(reason) {}

} // namespace bipedmc
