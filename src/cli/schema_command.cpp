// bipedmc schema: the documented schema of a study file (Markdown), generated from the
// settings' descriptions (base/describe.hpp).  The README's "Study files" section is this
// output (tests/test_schema.cpp).
#include <iostream>

#include "cli/commands.hpp"
#include "io/study_schema.hpp"

namespace bipedmc::cli {

std::function<int()> add_schema_command(CLI::App& app) {
  app.add_subcommand("schema", "Print the documented schema of a study file (Markdown: section, key, type, "
                               "default, unit, range, description)");
  return [] {
    std::cout << format_study_schema();
    return std::cout.flush() ? kExitOk : kExitIoError;
  };
}

} // namespace bipedmc::cli
