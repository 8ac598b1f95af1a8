#include "synthesis/checked_datasets.hpp"

#include <cmath>

#include "base/errors.hpp"

namespace bipedmc::synthesis {

void bad_dataset(const std::string& path, const std::string& where, const std::string& what) {
  throw InputError(path + ": " + where + ": " + what);
}

std::vector<double> checked_doubles(const std::string& path, const std::string& group, const H5Group& g,
                                    const std::string& name, std::size_t rows, std::size_t cols) {
  const std::string where = group + "/" + name;
  if (!g.contains(name)) bad_dataset(path, where, "missing");
  const H5Array<double> a = g.read_doubles(name);
  const bool shape_ok = cols == 0 ? (a.shape.size() == 1 && a.shape[0] == rows)
                                  : (a.shape.size() == 2 && a.shape[0] == rows && a.shape[1] == cols);
  if (!shape_ok) bad_dataset(path, where, "has the wrong shape");
  for (double v : a.values)
    if (!std::isfinite(v)) bad_dataset(path, where, "holds a value that is not finite");
  return a.values;
}

std::vector<std::int64_t> checked_integers(const std::string& path, const std::string& group,
                                           const H5Group& g, const std::string& name, std::size_t rows,
                                           std::int64_t lo, std::int64_t hi) {
  const std::string where = group + "/" + name;
  if (!g.contains(name)) bad_dataset(path, where, "missing");
  const H5Array<std::int64_t> a = g.read_ints(name);
  if (a.shape.size() != 1 || a.shape[0] != rows) bad_dataset(path, where, "has the wrong shape");
  for (std::int64_t v : a.values)
    if (v < lo || v > hi) bad_dataset(path, where, "holds a value out of range");
  return a.values;
}

std::size_t checked_rows(const std::string& path, const std::string& group, const H5Group& g,
                         const std::string& name, std::size_t max_rows) {
  const std::string where = group + "/" + name;
  if (!g.contains(name)) bad_dataset(path, where, "missing");
  const auto shape = g.open_dataset(name).shape();
  if (shape.size() != 1 || shape[0] == 0 || shape[0] > max_rows)
    bad_dataset(path, where, "has the wrong shape");
  return static_cast<std::size_t>(shape[0]);
}

} // namespace bipedmc::synthesis
