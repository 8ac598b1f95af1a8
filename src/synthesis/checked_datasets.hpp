// Checked reads of a synthesis file's tables (/front, /structures): every dataset's presence,
// shape and range is checked before a value of it is used (files are untrusted input, issue #31).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/hdf5_file.hpp"

namespace bipedmc::synthesis {

/// Throws InputError "PATH: WHERE: WHAT".
[[noreturn]] void bad_dataset(const std::string& path, const std::string& where, const std::string& what);

/// Dataset `name` of group `g` (at `group` in the file `path`): rows values (cols 0) or rows x cols,
/// every one finite.
std::vector<double> checked_doubles(const std::string& path, const std::string& group, const H5Group& g,
                                    const std::string& name, std::size_t rows, std::size_t cols);

/// Dataset `name` of `g`: rows integers, each in [lo, hi].
std::vector<std::int64_t> checked_integers(const std::string& path, const std::string& group,
                                           const H5Group& g, const std::string& name, std::size_t rows,
                                           std::int64_t lo, std::int64_t hi);

/// The row count of the 1-D dataset `name` of `g`, in [1, max_rows].
std::size_t checked_rows(const std::string& path, const std::string& group, const H5Group& g,
                         const std::string& name, std::size_t max_rows);

} // namespace bipedmc::synthesis
