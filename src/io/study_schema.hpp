// The documented schema of a study file, as Markdown: an archive over the settings'
// descriptions (base/describe.hpp).  `bipedmc schema` prints it, and the README's
// "Study files" section holds it between <!-- schema:begin --> and <!-- schema:end -->
// (tests/test_schema.cpp fails when they differ).
#pragma once

#include <string>

namespace bipedmc {

/// One table per section (key, type, default, unit, range, description) and its checks.
/// Headings are level 3 ("### [robot]").
std::string format_study_schema();

} // namespace bipedmc
