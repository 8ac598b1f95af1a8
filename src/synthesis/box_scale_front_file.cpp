#include "synthesis/box_scale_front_file.hpp"

#include <cmath>
#include <cstdint>

#include "base/errors.hpp"
#include "synthesis/checked_datasets.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc::synthesis {

void write_front(H5Group& root, const BoxScaleFront& f, std::size_t variables) {
  H5Group g = root.create_group("front");
  g.write_string_attribute("definition",
                           "one synthesis per box scale k (every parameter bound E -> k E), in the order "
                           "run: the grid, then the bisection of objective box_scale; the root holds the "
                           "chosen point's synthesis");
  std::vector<double> k, objective, y;
  std::vector<std::int64_t> bisection, certified, iterations, scenarios, simulations, binding, pareto;
  for (size_t i = 0; i < f.points.size(); ++i) {
    const FrontPoint& p = f.points[i];
    k.push_back(p.k), objective.push_back(p.objective);
    y.insert(y.end(), p.y.begin(), p.y.end());
    bisection.push_back(p.bisection ? 1 : 0), certified.push_back(p.certified ? 1 : 0);
    iterations.push_back(p.iterations), scenarios.push_back(p.scenarios),
        simulations.push_back(p.simulations);
    binding.push_back(p.binding);
    pareto.push_back(i < f.pareto.size() && f.pareto[i] ? 1 : 0);
  }
  const auto n = static_cast<hsize_t>(f.points.size());
  g.write_dataset("k", k);
  g.write_dataset("objective", objective);
  g.write_dataset("y", y.data(), n, static_cast<hsize_t>(variables));
  g.write_dataset("bisection", bisection.data(), n);
  g.write_dataset("certified", certified.data(), n);
  g.write_dataset("iterations", iterations.data(), n);
  g.write_dataset("scenarios", scenarios.data(), n);
  g.write_dataset("simulations", simulations.data(), n);
  g.write_dataset("binding", binding.data(), n);
  g.write_dataset("pareto", pareto.data(), n);
  g.write_int_attribute("chosen", f.chosen);
  g.write_int_attribute("complete", f.complete ? 1 : 0);
  g.write_int_attribute("simulations", f.simulations);
  if (std::isfinite(f.k_certified)) g.write_double_attribute("k_certified", f.k_certified);
  if (std::isfinite(f.k_failed)) g.write_double_attribute("k_failed", f.k_failed);
}

BoxScaleFront read_front(const std::string& path, const CampaignStudy& study, const SynthesisConfig& c) {
  const SynthesisResult root = read_synthesis(path, study, c); // the root as a synthesis file
  const std::size_t n = root.variables.size();
  const auto R = static_cast<std::int64_t>(root.requirements.size());
  const H5File file = H5File::open(path);
  if (!file.root().contains("front"))
    bad_dataset(path, "/front",
                "missing: the file was not written by a box-scale front (use --force to start anew)");
  const H5Group g = file.root().open_group("front");
  const std::size_t P = checked_rows(path, "/front", g, "k", 10000);
  const auto k = checked_doubles(path, "/front", g, "k", P, 0);
  const auto objective = checked_doubles(path, "/front", g, "objective", P, 0);
  const auto y = checked_doubles(path, "/front", g, "y", P, n);
  const auto bisection = checked_integers(path, "/front", g, "bisection", P, 0, 1);
  const auto certified = checked_integers(path, "/front", g, "certified", P, 0, 1);
  const auto iterations = checked_integers(path, "/front", g, "iterations", P, 0, 1000000);
  const auto scenarios = checked_integers(path, "/front", g, "scenarios", P, 0, INT64_MAX);
  const auto simulations = checked_integers(path, "/front", g, "simulations", P, 0, INT64_MAX);
  const auto binding = checked_integers(path, "/front", g, "binding", P, -1, R - 1);
  BoxScaleFront f;
  for (std::size_t i = 0; i < P; ++i) {
    if (!(k[i] > 0.0)) bad_dataset(path, "/front/k", "holds a scale that is not positive");
    FrontPoint p;
    p.k = k[i];
    p.bisection = bisection[i] != 0;
    p.certified = certified[i] != 0;
    p.objective = objective[i];
    p.y.assign(y.begin() + static_cast<long>(i * n), y.begin() + static_cast<long>((i + 1) * n));
    p.iterations = static_cast<int>(iterations[i]);
    p.scenarios = static_cast<long>(scenarios[i]);
    p.simulations = static_cast<long>(simulations[i]);
    p.binding = static_cast<int>(binding[i]);
    f.points.push_back(std::move(p));
  }
  return f;
}

} // namespace bipedmc::synthesis
