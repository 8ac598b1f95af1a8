// The HDF5 file of a sensitivity analysis (app/sensitivity_analysis.hpp): the design's unit
// points, every value, the indices per headline; written whole or not at all (exec/atomic_file).
#include "app/sensitivity_analysis.hpp"

#include <stdexcept>

#include "base/errors.hpp"
#include "exec/atomic_file.hpp"
#include "io/build_attributes.hpp"
#include "io/hdf5_file.hpp"
#include "report/headline.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

namespace {

void write_file(const std::string& path, const SensitivityAnalysis& a) {
  const StudyConfig& study = a.study;
  const sensitivity::SaltelliBase& base = a.base;
  const sensitivity::MorrisDesign* morris = a.morris.get();
  const std::vector<double>& unit = a.unit;
  const std::vector<double>& values = a.values;
  const std::vector<double>& morris_values = a.morris_values;
  H5File file = H5File::create(path, H5File::Create::kTruncate);
  {
    H5Group root = file.root();
    write_provenance(root, "sensitivity", study);
    std::vector<std::string> names, headlines;
    for (int c : a.active)
      names.push_back(kSampledNames[static_cast<size_t>(c)]);
    for (const Headline& h : kHeadlines)
      headlines.push_back(h.name);
    root.write_strings_attribute("coordinates", names);
    root.write_strings_attribute("headlines", headlines);
    const int d = a.d();
    H5Group sobol = root.create_group("sobol");
    sobol.write_int_attribute("N", base.n);
    sobol.write_int_attribute("d", d);
    sobol.write_int_attribute("evaluations", base.evaluations());
    sobol.write_string_attribute("design",
                                 "Saltelli: blocks A, B, A_B^(i) (i = 0..d-1) of N rows each; A, B from "
                                 "the 2d-dimensional Sobol' sequence");
    sobol.write_string_attribute("estimators", "S: Saltelli 2010; ST: Jansen 1999; percentile bootstrap");
    sobol.write_dataset("unit_points", unit.data(), static_cast<hsize_t>(base.evaluations()),
                        static_cast<hsize_t>(d));
    sobol.write_dataset("values", values.data(), static_cast<hsize_t>(base.evaluations()), kNumHeadlines);
    for (size_t h = 0; h < kHeadlines.size(); ++h) {
      const SensitivityMetric& r = a.metrics[h];
      H5Group g = root.create_group(kHeadlines[h].name);
      g.write_string_attribute("units", kHeadlines[h].units);
      g.write_int_attribute("estimated", r.estimated);
      if (!r.estimated) {
        g.write_string_attribute("note", r.note);
        continue;
      }
      g.write_double_attribute("variance", r.sobol.variance);
      g.write_double_attribute("level", r.sobol.level);
      g.write_dataset("first", r.sobol.first);
      g.write_dataset("first_lo", r.sobol.first_lo);
      g.write_dataset("first_hi", r.sobol.first_hi);
      g.write_dataset("total", r.sobol.total);
      g.write_dataset("total_lo", r.sobol.total_lo);
      g.write_dataset("total_hi", r.sobol.total_hi);
      g.write_dataset("prcc", r.prcc);
      if (r.morris_estimated) {
        g.write_dataset("morris_mu_star", r.morris.mu_star);
        g.write_dataset("morris_mu", r.morris.mu);
        g.write_dataset("morris_sigma", r.morris.sigma);
      }
    }
    if (morris) {
      H5Group m = root.create_group("morris");
      m.write_int_attribute("trajectories", morris->r);
      m.write_int_attribute("levels", morris->levels);
      m.write_dataset("unit_points", morris->points.data(), static_cast<hsize_t>(morris->evaluations()),
                      static_cast<hsize_t>(d));
      m.write_dataset("values", morris_values.data(), static_cast<hsize_t>(morris->evaluations()),
                      kNumHeadlines);
    }
  }
  file.close();
}

} // namespace

void write_sensitivity(const std::string& path, const SensitivityAnalysis& a, bool overwrite) {
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        try {
          write_file(tmp, a);
        } catch (const OutputError&) {
          throw;
        } catch (const std::runtime_error& e) {
          throw OutputError(path, e.what()); // an HDF5 failure, e.g. a full disk: exit 3
        }
      },
      overwrite);
}

} // namespace bipedmc
