#include "app/synthesis_pipeline.hpp"

#include <filesystem>

#include "base/errors.hpp"
#include "exec/atomic_file.hpp"
#include "exec/stop_signal.hpp"
#include "exec/thread_count.hpp"
#include "io/study_writer.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc {

Synthesis synthesize_study(const StudyConfig& study, const SynthesisRequest& request) {
  synthesis::validate_synthesis(study, study.synthesis);
  if (request.resume && request.force) throw UsageError("--resume and --force exclude each other");
  if (request.resume && request.out.empty()) throw UsageError("--resume needs the file to continue (--out)");
  const bool exists = !request.out.empty() && std::filesystem::exists(request.out);
  if (exists && !request.resume && !request.force) throw OutputExists(request.out);
  if (!request.write_study.empty() && std::filesystem::exists(request.write_study) && !request.force)
    throw OutputExists(request.write_study);
  Synthesis s;
  synthesis::SynthesisResult previous;
  if (request.resume && exists) {
    previous = synthesis::read_synthesis(request.out, study, study.synthesis);
    s.resumed = true;
  }
  synthesis::SynthesisOptions o;
  o.threads = thread_count(request.threads, study.campaign.threads);
  o.progress = request.progress;
  if (!request.out.empty())
    o.checkpoint = [&](const synthesis::SynthesisResult& r) {
      synthesis::write_synthesis(request.out, study, study.synthesis, r, true);
    };
  {
    const StopSignalGuard signals;
    s.result =
        synthesis::synthesize(study, study.synthesis, study.margin, o, s.resumed ? &previous : nullptr);
  }
  if (!request.out.empty()) synthesis::write_synthesis(request.out, study, study.synthesis, s.result, true);
  if (!request.write_study.empty())
    write_text_file_atomically(request.write_study, synthesized_study_text(study, s.result, request.out),
                               true);
  s.summary = synthesis::synthesis_summary(study, study.synthesis, s.result);
  return s;
}

std::string synthesized_study_text(const StudyConfig& study, const synthesis::SynthesisResult& r,
                                   const std::string& out) {
  StudyConfig w = study;
  w.controller = r.gains;
  w.implementation.velocity_filter = r.velocity_filter;
  w.name = study.name + "_synthesized";
  std::string header = "Written by `bipedmc synthesize " + study.source_path + "`" +
                       (out.empty() ? std::string() : " (" + out + ")") + ": the study with the " +
                       (r.certified ? "certified" : "best (NOT certified)") + " gains of robust synthesis.";
  if (!r.certified) header += "\n" + r.infeasibility.statement;
  return format_study_toml(w, header);
}

} // namespace bipedmc
