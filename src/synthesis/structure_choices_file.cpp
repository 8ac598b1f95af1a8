#include "synthesis/structure_choices_file.hpp"

#include <cmath>
#include <cstdint>

#include "base/errors.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc::synthesis {

namespace {

[[noreturn]] void bad(const std::string& path, const std::string& where, const std::string& what) {
  throw InputError(path + ": " + where + ": " + what);
}

std::vector<double> doubles(const std::string& path, const H5Group& g, const std::string& name,
                            std::size_t rows, std::size_t cols) {
  if (!g.contains(name)) bad(path, "/structures/" + name, "missing");
  const H5Array<double> a = g.read_doubles(name);
  const bool shape_ok = cols == 0 ? (a.shape.size() == 1 && a.shape[0] == rows)
                                  : (a.shape.size() == 2 && a.shape[0] == rows && a.shape[1] == cols);
  if (!shape_ok) bad(path, "/structures/" + name, "has the wrong shape");
  for (double v : a.values)
    if (!std::isfinite(v)) bad(path, "/structures/" + name, "holds a value that is not finite");
  return a.values;
}

std::vector<std::int64_t> integers(const std::string& path, const H5Group& g, const std::string& name,
                                   std::size_t rows, std::int64_t lo, std::int64_t hi) {
  if (!g.contains(name)) bad(path, "/structures/" + name, "missing");
  const H5Array<std::int64_t> a = g.read_ints(name);
  if (a.shape.size() != 1 || a.shape[0] != rows) bad(path, "/structures/" + name, "has the wrong shape");
  for (std::int64_t v : a.values)
    if (v < lo || v > hi) bad(path, "/structures/" + name, "holds a value out of range");
  return a.values;
}

template <class T, std::size_t N> std::int64_t index_of(const Choices<T, N>& table, T value) {
  for (std::size_t i = 0; i < N; ++i)
    if (table[i].second == value) return static_cast<std::int64_t>(i);
  return 0;
}

template <class T, std::size_t N> std::vector<std::string> names_of(const Choices<T, N>& table) {
  std::vector<std::string> n;
  for (const auto& [name, v] : table)
    n.emplace_back(name);
  return n;
}

} // namespace

void write_structures(H5Group& root, const StructureSet& s, std::size_t variables) {
  H5Group g = root.create_group("structures");
  g.write_string_attribute("definition", "one synthesis per structural choice ([synthesis] distribution and "
                                         "integral_start); the root holds the chosen structure's synthesis");
  std::vector<std::int64_t> d, i, certified, iterations, simulations, violated;
  std::vector<double> objective, y, violation;
  for (const StructureRun& r : s.runs) {
    d.push_back(index_of(kTorqueDistributionChoices, r.structure.distribution));
    i.push_back(index_of(kIntegralStartChoices, r.structure.integral_start));
    certified.push_back(r.certified ? 1 : 0), iterations.push_back(r.iterations);
    simulations.push_back(r.simulations), violated.push_back(r.violated);
    objective.push_back(r.objective), violation.push_back(r.violation);
    y.insert(y.end(), r.y.begin(), r.y.end());
  }
  const auto n = static_cast<hsize_t>(s.runs.size());
  g.write_dataset("distribution", d.data(), n)
      .write_strings_attribute("names", names_of(kTorqueDistributionChoices));
  g.write_dataset("integral_start", i.data(), n)
      .write_strings_attribute("names", names_of(kIntegralStartChoices));
  g.write_dataset("certified", certified.data(), n);
  g.write_dataset("objective", objective);
  g.write_dataset("y", y.data(), n, static_cast<hsize_t>(variables));
  g.write_dataset("iterations", iterations.data(), n);
  g.write_dataset("simulations", simulations.data(), n);
  g.write_dataset("violated", violated.data(), n);
  g.write_dataset("violation", violation);
  g.write_int_attribute("chosen", s.chosen);
  g.write_int_attribute("complete", s.complete ? 1 : 0);
  g.write_int_attribute("simulations", s.simulations);
}

StructureSet read_structures(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c) {
  const SynthesisResult root = read_synthesis(path, study, c); // the root as a synthesis file
  const std::size_t n = root.variables.size();
  const auto R = static_cast<std::int64_t>(root.requirements.size());
  const H5File file = H5File::open(path);
  if (!file.root().contains("structures"))
    bad(path, "/structures",
        "missing: the file was not written by a synthesis of structural choices (use --force)");
  const H5Group g = file.root().open_group("structures");
  if (!g.contains("certified")) bad(path, "/structures/certified", "missing");
  const auto shape = g.open_dataset("certified").shape();
  if (shape.size() != 1 || shape[0] == 0 || shape[0] > 1000)
    bad(path, "/structures/certified", "has the wrong shape");
  const auto P = static_cast<std::size_t>(shape[0]);
  const auto d = integers(path, g, "distribution", P, 0,
                          static_cast<std::int64_t>(kTorqueDistributionChoices.size()) - 1);
  const auto i =
      integers(path, g, "integral_start", P, 0, static_cast<std::int64_t>(kIntegralStartChoices.size()) - 1);
  const auto certified = integers(path, g, "certified", P, 0, 1);
  const auto objective = doubles(path, g, "objective", P, 0);
  const auto y = doubles(path, g, "y", P, n);
  const auto iterations = integers(path, g, "iterations", P, 0, 1000000);
  const auto simulations = integers(path, g, "simulations", P, 0, INT64_MAX);
  const auto violated = integers(path, g, "violated", P, 0, R);
  const auto violation = doubles(path, g, "violation", P, 0);
  StructureSet s;
  for (std::size_t k = 0; k < P; ++k) {
    StructureRun r;
    r.structure.distribution = kTorqueDistributionChoices[static_cast<size_t>(d[k])].second;
    r.structure.integral_start = kIntegralStartChoices[static_cast<size_t>(i[k])].second;
    r.certified = certified[k] != 0;
    r.objective = objective[k];
    r.y.assign(y.begin() + static_cast<long>(k * n), y.begin() + static_cast<long>((k + 1) * n));
    r.iterations = static_cast<int>(iterations[k]);
    r.simulations = static_cast<long>(simulations[k]);
    r.violated = static_cast<int>(violated[k]);
    r.violation = violation[k];
    s.runs.push_back(std::move(r));
  }
  return s;
}

} // namespace bipedmc::synthesis
