// Writer of study files: the inverse of io/study_file.hpp.  format_study_toml writes every
// section and key the reader accepts, numbers in their shortest round-trip form, so that
// parse_study(format_study_toml(s)) reproduces every field of s bit for bit (source_path and
// source_text excepted: they describe the file, not the study).  Keys whose default means "not
// given" are omitted at that default: campaign.target_epsilon / target_delta = 0, tune.mu_max = 0,
// tune.tau_max = +inf (Meta::not_given).  The writer is an archive over the settings'
// descriptions (base/describe.hpp), like the reader: both follow the description's order.
#pragma once

#include <stdexcept>
#include <string>

#include "config/study_config.hpp"

namespace bipedmc {

/// The study as a complete TOML study file (every key written, defaults included).  `header`
/// is written first, each of its lines as a '#' comment.  Throws std::invalid_argument when the
/// study cannot be expressed by the schema: a non-finite number, a [perturbation] group whose
/// errors mix signs (the file has one direction per group), only one of
/// campaign.target_epsilon / target_delta set, or a seed above 2^63 - 1 (TOML integers).
std::string format_study_toml(const StudyConfig& study, const std::string& header = "");

/// Shortest decimal form of a finite x that reads back (std::istream, as toml11 reads it) as
/// exactly x, always as a TOML float: "30.0", "0.1", "1e-07", "-0.0".
std::string format_toml_float(double x);

/// `s` as a TOML basic string with quotes and escapes.
std::string format_toml_string(const std::string& s);

} // namespace bipedmc
