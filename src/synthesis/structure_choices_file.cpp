#include "synthesis/structure_choices_file.hpp"

#include <cmath>
#include <cstdint>

#include "base/errors.hpp"
#include "synthesis/checked_datasets.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc::synthesis {

namespace {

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
    bad_dataset(path, "/structures",
                "missing: the file was not written by a synthesis of structural choices (use --force)");
  const H5Group g = file.root().open_group("structures");
  const std::size_t P = checked_rows(path, "/structures", g, "certified", 1000);
  const auto d = checked_integers(path, "/structures", g, "distribution", P, 0,
                                  static_cast<std::int64_t>(kTorqueDistributionChoices.size()) - 1);
  const auto i = checked_integers(path, "/structures", g, "integral_start", P, 0,
                                  static_cast<std::int64_t>(kIntegralStartChoices.size()) - 1);
  const auto certified = checked_integers(path, "/structures", g, "certified", P, 0, 1);
  const auto objective = checked_doubles(path, "/structures", g, "objective", P, 0);
  const auto y = checked_doubles(path, "/structures", g, "y", P, n);
  const auto iterations = checked_integers(path, "/structures", g, "iterations", P, 0, 1000000);
  const auto simulations = checked_integers(path, "/structures", g, "simulations", P, 0, INT64_MAX);
  const auto violated = checked_integers(path, "/structures", g, "violated", P, 0, R);
  const auto violation = checked_doubles(path, "/structures", g, "violation", P, 0);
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
