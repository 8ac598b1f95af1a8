#include "app/synthesis_pipeline.hpp"

#include <filesystem>
#include <functional>
#include <tuple>
#include <utility>

#include "base/errors.hpp"
#include "exec/atomic_file.hpp"
#include "exec/stop_signal.hpp"
#include "exec/thread_count.hpp"
#include "io/study_writer.hpp"
#include "synthesis/box_scale_front_file.hpp"
#include "synthesis/structure_choices_file.hpp"
#include "synthesis/synthesis_file.hpp"

namespace bipedmc {

namespace {

/// A synthesis made of a table of runs (the front's points, the structures): the table of an
/// interrupted file read for --resume, every run checkpointed (the root holds the run just
/// finished, marked incomplete, and the table the runs so far), the file written complete with
/// the chosen run's synthesis at the root.  `read`, `write` and `run` are the table's own; `run`
/// returns the table and the chosen run's synthesis.
template <class Table> struct TableRun {
  Table table;
  synthesis::SynthesisResult result;
  bool resumed = false;
};

template <class Table, class Read, class Write, class Run>
TableRun<Table> run_table(const StudyConfig& study, const SynthesisRequest& request, bool exists,
                          const Read& read, const Write& write, const Run& run) {
  TableRun<Table> t;
  Table previous;
  if (request.resume && exists) {
    previous = read(request.out, study, study.synthesis);
    t.resumed = true;
  }
  synthesis::SynthesisOptions o;
  o.threads = thread_count(request.threads, study.campaign.threads);
  o.progress = request.progress;
  std::function<void(const Table&, const synthesis::SynthesisResult&)> checkpoint;
  if (!request.out.empty())
    checkpoint = [&](const Table& table, const synthesis::SynthesisResult& last) {
      synthesis::SynthesisResult r = last;
      r.complete = false;
      synthesis::write_synthesis(request.out, study, study.synthesis, r, true,
                                 [&](H5Group& root) { write(root, table, r.variables.size()); });
    };
  {
    const StopSignalGuard signals;
    std::tie(t.table, t.result) = run(o, checkpoint, t.resumed ? &previous : nullptr);
  }
  if (!request.out.empty())
    synthesis::write_synthesis(request.out, study, study.synthesis, t.result, true,
                               [&](H5Group& root) { write(root, t.table, t.result.variables.size()); });
  return t;
}

/// The front (synthesis/box_scale_front.hpp).
Synthesis synthesize_front_of_study(const StudyConfig& study, const SynthesisRequest& request, bool exists) {
  auto t = run_table<synthesis::BoxScaleFront>(
      study, request, exists, synthesis::read_front, synthesis::write_front,
      [&](const synthesis::SynthesisOptions& o, const synthesis::FrontCheckpoint& c,
          const synthesis::BoxScaleFront* resume) {
        synthesis::FrontOutcome x =
            synthesis::synthesize_front(study, study.synthesis, study.margin, o, c, resume);
        return std::make_pair(std::move(x.front), std::move(x.result));
      });
  Synthesis s;
  s.has_front = true;
  s.resumed = t.resumed;
  s.result = std::move(t.result);
  s.front = std::move(t.table);
  if (!request.write_study.empty())
    write_text_file_atomically(request.write_study,
                               synthesized_study_text(study, s.result, request.out, &s.front), true);
  s.summary = synthesis::front_summary(study.synthesis, s.front) +
              synthesis::synthesis_summary(study, study.synthesis, s.result);
  return s;
}

/// The structural choices (synthesis/structure_choices.hpp).
Synthesis synthesize_structures_of_study(const StudyConfig& study, const SynthesisRequest& request,
                                         bool exists) {
  auto t = run_table<synthesis::StructureSet>(
      study, request, exists, synthesis::read_structures, synthesis::write_structures,
      [&](const synthesis::SynthesisOptions& o, const synthesis::StructureCheckpoint& c,
          const synthesis::StructureSet* resume) {
        synthesis::StructureOutcome x =
            synthesis::synthesize_structures(study, study.synthesis, study.margin, o, c, resume);
        return std::make_pair(std::move(x.set), std::move(x.result));
      });
  Synthesis s;
  s.has_structures = true;
  s.resumed = t.resumed;
  s.result = std::move(t.result);
  s.structures = std::move(t.table);
  if (!request.write_study.empty())
    write_text_file_atomically(request.write_study, synthesized_study_text(study, s.result, request.out),
                               true);
  s.summary = synthesis::structures_summary(s.structures) +
              synthesis::synthesis_summary(study, study.synthesis, s.result);
  return s;
}

} // namespace

Synthesis synthesize_study(const StudyConfig& study, const SynthesisRequest& request) {
  synthesis::validate_synthesis(study, study.synthesis);
  if (request.resume && request.force) throw UsageError("--resume and --force exclude each other");
  if (request.resume && request.out.empty()) throw UsageError("--resume needs the file to continue (--out)");
  const bool exists = !request.out.empty() && std::filesystem::exists(request.out);
  if (exists && !request.resume && !request.force) throw OutputExists(request.out);
  if (!request.write_study.empty() && std::filesystem::exists(request.write_study) && !request.force)
    throw OutputExists(request.write_study);
  Synthesis s;
  if (synthesis::front_requested(study.synthesis)) return synthesize_front_of_study(study, request, exists);
  if (synthesis::structures_requested(study.synthesis))
    return synthesize_structures_of_study(study, request, exists);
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
                                   const std::string& out, const synthesis::BoxScaleFront* front) {
  StudyConfig w = study;
  w.controller = r.gains;
  w.implementation.velocity_filter = r.velocity_filter;
  w.name = study.name + "_synthesized";
  std::string header = "Written by `bipedmc synthesize " + study.source_path + "`" +
                       (out.empty() ? std::string() : " (" + out + ")") + ": the study with the " +
                       (r.certified ? "certified" : "best (NOT certified)") + " gains of robust synthesis.";
  if (front != nullptr && front->chosen >= 0)
    header += "\nSynthesised on the parameter box scaled by k = " +
              format_number(front->points[static_cast<size_t>(front->chosen)].k) +
              " (synthesis.box_scale); " + "[uncertainty] below is the study's own box.";
  if (!r.certified) header += "\n" + r.infeasibility.statement;
  return format_study_toml(w, header);
}

} // namespace bipedmc
