// Variance-based sensitivity of every headline metric to the active coordinates of the study's
// uncertainty box (`bipedmc sensitivity`; src/app/README.md): Sobol' first-order and total
// indices by Saltelli's design (src/uq/sobol_indices.hpp), N (d + 2) simulations, d the number of
// coordinates with a bound > 0 (20 for the paper's box); Morris screening
// (src/uq/morris_screening.hpp), R (d + 1) simulations; beside them the PRCC of the 2N
// independent points of the Saltelli matrices A and B.  The unit points are mapped into the box
// as the campaign's sampler does (Sampler::map_unit: E u one-sided, E (2u - 1) symmetric for the
// uniform default, each marginal's quantile otherwise; a study with a correlation is refused, the
// indices being defined for independent inputs).  Every point is a point of the box
// (Point::free: the study's implementation, noise stream 0) on the parallel loop, results in
// slots by index: bit-identical for any thread count.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "config/study_config.hpp"
#include "uq/morris_screening.hpp"
#include "uq/sobol_indices.hpp"

namespace bipedmc {

struct SensitivityOptions {
  long samples = 256;  ///< N of the Saltelli design
  int morris = 20;     ///< Morris trajectories R (0: no screening)
  int bootstrap = 500; ///< resamples of the index intervals
  int threads = 0;     ///< 0: the study's, 0 there all cores
  bool progress = true;
};

/// What the analysis found for one headline metric.
struct SensitivityMetric {
  bool estimated = false;
  std::string note; ///< why not estimated
  sensitivity::SobolIndices sobol;
  std::vector<double> prcc;
  sensitivity::MorrisResult morris;
  bool morris_estimated = false;
};

/// The analysis: its design, every point and value, and the indices per headline (kHeadlines order).
struct SensitivityAnalysis {
  StudyConfig study;
  SensitivityOptions options;
  std::vector<int> active; ///< the box's active coordinates (indices into kSampledNames)
  bool uniform_independent = true;
  sensitivity::SaltelliBase base;
  std::vector<double> unit;   ///< base.evaluations() x d unit points
  std::vector<double> values; ///< base.evaluations() x kNumHeadlines headline values (NaN: none)
  std::unique_ptr<sensitivity::MorrisDesign> morris;
  std::vector<double> morris_values; ///< morris->evaluations() x kNumHeadlines
  std::vector<SensitivityMetric> metrics;
  long failed = 0; ///< evaluations whose status is not ok
  int threads = 1;
  double wall_time = 0.0;

  int d() const { return static_cast<int>(active.size()); }
  long simulations() const;
};

/// Runs the analysis.  Throws RefusalError for a correlated box, UsageError for a box without an
/// active coordinate.
SensitivityAnalysis sensitivity_analysis(const StudyConfig& study, const SensitivityOptions& options);

/// The Markdown report: the Sobol' ranking beside the PRCC ranking and their disagreements.
std::string sensitivity_markdown(const SensitivityAnalysis& a);

/// Writes the HDF5 file (points, values, indices; exec/atomic_file: whole or not at all).
/// Throws OutputError, OutputExists when `path` exists and `overwrite` is false.
void write_sensitivity(const std::string& path, const SensitivityAnalysis& a, bool overwrite);

} // namespace bipedmc
