// Reader of study files: TOML (read with toml11) into the plain structs of
// config/study_config.hpp.  Every section and key is optional (the struct defaults
// apply), unknown keys and sections are errors, and every value is validated.
// The reader is an archive over the settings' descriptions (base/describe.hpp); the schema
// (sections, keys, types, defaults, units and ranges) is the output of `bipedmc schema`.
#pragma once

#include <stdexcept>
#include <string>

#include "base/errors.hpp"

#include "config/study_config.hpp"

namespace bipedmc {

/// Error in a study file: names the file and the key (dotted path, e.g. "controller.Lambda").
/// what() is one line, "<file>: key '<key>': <problem>", or "<file>: <problem>" when the
/// error has no key (file cannot be read, invalid TOML).
class StudyError : public InputError {
public:
  StudyError(std::string file, std::string key, std::string what);

  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  /// The problem alone, without file and key.
  const std::string& problem() const { return problem_; }

private:
  std::string file_, key_, problem_;
};

/// Reads, parses and validates the study file at `path`; throws StudyError.
/// The result's source_path is `path` and its source_text the file's full text.
StudyConfig load_study(const std::string& path);

/// Same from the text of a study file; `file_name` is used in messages only.
/// The result's source_text is `text`; its source_path is left empty.
StudyConfig parse_study(const std::string& text, const std::string& file_name);

} // namespace bipedmc
