// Robust gain synthesis of a study as `bipedmc synthesize` and Python bipedmc.synthesize run it
// (src/synthesis/README.md): the output file checked, resumed or started, checkpointed after
// every outer iteration, written complete, and the certified gains written as a study.
#pragma once

#include <string>

#include "config/study_config.hpp"
#include "synthesis/box_scale_front.hpp"
#include "synthesis/robust_synthesis.hpp"
#include "synthesis/structure_choices.hpp"

namespace bipedmc {

struct SynthesisRequest {
  std::string out;         ///< the HDF5 file ("": none, nothing checkpointed)
  std::string write_study; ///< the study with the final gains ("": not written)
  bool resume = false;     ///< continue `out`, a checkpoint of the same study
  bool force = false;      ///< replace `out` and `write_study`
  int threads = 0;         ///< 0: campaign.threads, 0 there all cores
  bool progress = true;
};

struct Synthesis {
  synthesis::SynthesisResult result; ///< the synthesis (with a front: the chosen point's)
  /// [synthesis] box_scale other than 1 or objective box_scale: the front, one synthesis per box
  /// scale (synthesis/box_scale_front.hpp); `result` is its chosen point's.
  bool has_front = false;
  synthesis::BoxScaleFront front;
  /// [synthesis] distribution or integral_start lists: one synthesis per structural choice
  /// (synthesis/structure_choices.hpp); `result` is the chosen structure's.
  bool has_structures = false;
  synthesis::StructureSet structures;
  std::string summary; ///< synthesis_summary (and front_summary or structures_summary)
  bool resumed = false;
};

/// Validates, then runs the synthesis.  Throws StudyError (bad [synthesis] or no
/// [requirements]), UsageError (--resume with --force, or --resume without a file), OutputExists
/// (a file without --force / --resume), InputError (a --resume file that is not this study's),
/// SearchInterrupted on a stop request (the file keeps every complete iteration).
Synthesis synthesize_study(const StudyConfig& study, const SynthesisRequest& request);

/// The study with the final gains of `r`, as a study file (its [synthesis] kept).
std::string synthesized_study_text(const StudyConfig& study, const synthesis::SynthesisResult& r,
                                   const std::string& out, const synthesis::BoxScaleFront* front = nullptr);

} // namespace bipedmc
