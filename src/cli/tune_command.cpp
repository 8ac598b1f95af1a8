// bipedmc tune TUNE_STUDY --out FILE.h5 [--threads N] [--quiet] [--gain-sets G] [--samples M]
//                         [--json FILE] [--write-study OUT.toml] [--resume] [--force]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/campaign_file.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "exec/atomic_file.hpp"
#include "exec/stop_signal.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"
#include "tune/tune_sweep.hpp"

namespace bipedmc::cli {

namespace {

struct TuneArgs {
  std::string study;
  TuneOptions options;
  bool quiet = false;
  std::string json;
  std::string write_study;
};

std::string num(double x, int digits = 4) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

/// The table of gain sets: varied factors, objectives, Pareto (P) and feasibility (F) marks.
void print_table(std::ostream& out, const StudyConfig& study, const TuneSweep& s) {
  const std::vector<int> varied = varied_factors(study.tune);
  char line[512];
  std::string header = "   g  P F R";
  for (int f : varied) {
    std::snprintf(line, sizeof line, " %13s", kGainFactorNames[static_cast<size_t>(f)]);
    header += line;
  }
  for (int k = 0; k < kNumTuneObjectives; ++k) {
    std::snprintf(line, sizeof line, " %10s",
                  k == kLyapunovViolations ? "lyap_viol"
                  : k == kNuDesignWorst    ? "nu_design"
                                           : kTuneObjectiveNames[static_cast<size_t>(k)]);
    header += line;
  }
  out << header << "\n" << std::string(header.size(), '-') << "\n";
  for (long g = 0; g < s.size(); ++g) {
    const auto& o = s.objectives[static_cast<size_t>(g)];
    const bool feasible =
        check_constraints(o, s.constraints, s.samples, s.requirement_failures[static_cast<size_t>(g)]).all();
    std::snprintf(line, sizeof line, "%4ld%s %s %s %s", g,
                  s.gain_sets[static_cast<size_t>(g)].base ? "b" : " ",
                  s.pareto[static_cast<size_t>(g)] ? "*" : ".", feasible ? "+" : ".",
                  g == s.recommendation.index ? "<" : " ");
    std::string row = line;
    for (int f : varied) {
      std::snprintf(line, sizeof line, " %13.4f",
                    s.gain_sets[static_cast<size_t>(g)].scale[static_cast<size_t>(f)]);
      row += line;
    }
    for (int k = 0; k < kNumTuneObjectives; ++k) {
      std::snprintf(line, sizeof line, " %10s", num(o[static_cast<size_t>(k)]).c_str());
      row += line;
    }
    out << row << "\n";
  }
  out << "\nb: the study's own gains; P *: Pareto set over (";
  for (size_t k = 0; k < s.pareto_objectives.size(); ++k)
    out << (k ? ", " : "") << kTuneObjectiveNames[static_cast<size_t>(s.pareto_objectives[k])];
  out << "); F +: meets " << describe(s.constraints) << "; R <: recommended\n";
  out << "e_worst, e_q99: max_i max_t |e_i| / (" << num(study.tune.tracking_scale[0]) << " m, "
      << num(study.tune.tracking_scale[1]) << " m, " << num(study.tune.tracking_scale[2])
      << " rad); tau_peak, chattering [N m]\n";
}

std::string vec(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i)
    s += (i ? ", " : "") + num(v[i], 6);
  return s + "]";
}

void print_gains(std::ostream& out, const char* label, const ControllerConfig& c, bool alpha_from_epsilon) {
  out << label << "Lambda = " << vec(c.Lambda.data(), 3) << " 1/s, sigma = " << vec(c.sigma.data(), 3)
      << ", eta = " << vec(c.eta.data(), 5) << " N m, epsilon = " << vec(c.epsilon.data(), 3);
  if (alpha_from_epsilon)
    out << ", alpha from (21)\n";
  else
    out << ", alpha = " << vec(c.alpha.data(), 3) << "\n";
}

void print_summary(std::ostream& out, const StudyConfig& study, const TuneSweep& s, const std::string& path) {
  out << "tune            " << path << "\n";
  out << "sweep           " << s.size() << " gain sets (" << to_string(study.tune.design) << ") x "
      << s.samples << " common samples (" << to_string(study.campaign.design) << ", seed "
      << study.campaign.seed << "), " << s.computed << " simulations by this run on " << s.threads
      << " threads in " << num(s.wall_time, 3) << " s\n";
  long pareto = 0;
  for (char p : s.pareto)
    pareto += p != 0;
  out << "pareto set      " << pareto << " of " << s.size() << " gain sets\n";
  const bool eps = study.controller.alpha_from_epsilon;
  if (s.recommendation.index >= 0) {
    const long g = s.recommendation.index;
    out << "recommended     " << s.recommendation.reason << "\n";
    const GainSet& set = s.gain_sets[static_cast<size_t>(g)];
    out << "  factors       ";
    for (int f : varied_factors(study.tune))
      out << kGainFactorNames[static_cast<size_t>(f)] << " " << num(set.scale[static_cast<size_t>(f)], 5)
          << "  ";
    out << "\n";
    print_gains(out, "  gains         ", s.controllers[static_cast<size_t>(g)], eps);
    const auto& o = s.objectives[static_cast<size_t>(g)];
    out << "  objectives    ";
    for (int k = 0; k < kNumTuneObjectives; ++k)
      out << kTuneObjectiveNames[static_cast<size_t>(k)] << " " << num(o[static_cast<size_t>(k)]) << "  ";
    out << "\n";
  } else {
    out << "recommended     none: " << s.recommendation.reason << "\n";
  }
  print_gains(out, "base gains      ", study.controller, eps);
  if (study.tune.include_base) {
    const auto& o = s.objectives[0];
    out << "  objectives    ";
    for (int k = 0; k < kNumTuneObjectives; ++k)
      out << kTuneObjectiveNames[static_cast<size_t>(k)] << " " << num(o[static_cast<size_t>(k)]) << "  ";
    out << "\n";
  }
}

nlohmann::json finite_or_string(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

void write_json(const std::string& path, const StudyConfig& study, const TuneSweep& s,
                const std::string& out_path) {
  nlohmann::json j;
  j["file"] = out_path;
  j["study"] = study.source_path;
  j["samples"] = s.samples;
  j["constraints"] = {{"mu_max", s.constraints.mu_max},
                      {"tau_max", finite_or_string(s.constraints.tau_max)},
                      {"max_failures", s.constraints.max_failures},
                      {"require_lyapunov", s.constraints.require_lyapunov},
                      {"text", describe(s.constraints)}};
  j["objective"] = kTuneObjectiveNames[static_cast<size_t>(s.objective)];
  j["recommended"] = s.recommendation.index;
  j["closest"] = s.recommendation.closest;
  j["reason"] = s.recommendation.reason;
  nlohmann::json sets = nlohmann::json::array();
  for (long g = 0; g < s.size(); ++g) {
    nlohmann::json e;
    e["index"] = g;
    e["base"] = s.gain_sets[static_cast<size_t>(g)].base;
    for (int f = 0; f < kNumGainFactors; ++f)
      e["scale"][kGainFactorNames[static_cast<size_t>(f)]] =
          s.gain_sets[static_cast<size_t>(g)].scale[static_cast<size_t>(f)];
    for (int k = 0; k < kNumTuneObjectives; ++k)
      e["objectives"][kTuneObjectiveNames[static_cast<size_t>(k)]] =
          finite_or_string(s.objectives[static_cast<size_t>(g)][static_cast<size_t>(k)]);
    e["pareto"] = s.pareto[static_cast<size_t>(g)] != 0;
    e["feasible"] = check_constraints(s.objectives[static_cast<size_t>(g)], s.constraints, s.samples,
                                      s.requirement_failures[static_cast<size_t>(g)])
                        .all();
    e["requirement_failures"] = s.requirement_failures[static_cast<size_t>(g)];
    sets.push_back(e);
  }
  j["gain_sets"] = sets;
  write_text_file_atomically(path, j.dump(2) + "\n", true);
}

/// The base study with the recommended gains, as a study file (alpha_from_epsilon and [tune] kept).
void write_recommended_study(const std::string& path, const StudyConfig& study, const TuneSweep& s,
                             const std::string& sweep_path) {
  StudyConfig rec = study;
  rec.controller = s.controllers[static_cast<size_t>(s.recommendation.index)];
  rec.name = study.name + "_tuned"; // [tune] kept: the file is a tune study around the new gains
  const std::string header =
      "Written by `bipedmc tune " + study.source_path + "` (" + sweep_path +
      "): the base study with recommended gain set " + std::to_string(s.recommendation.index) + ".\n" +
      s.recommendation.reason + "\nThe sweep judged it on samples 0.." + std::to_string(s.samples - 1) +
      " of campaign.seed " + std::to_string(study.campaign.seed) + " (design " +
      to_string(study.campaign.design) +
      "): a campaign of this file with that seed reuses them.  Verify on fresh samples "
      "(bipedmc campaign OUT.toml --seed <another>), or certify at the worst case of the "
      "box with bipedmc synthesize.";
  write_text_file_atomically(path, format_study_toml(rec, header), true);
}

int run(const TuneArgs& args) {
  // SIGINT / SIGTERM stop the sweep and are answered after it too: never the default action
  // once its file exists (exec/stop_signal.hpp).
  hold_stop_signals();
  StudyConfig study;
  TuneOptions opt = args.options;
  try {
    study = load_study(args.study);
    validate_tune(study, study.tune, opt);
  } catch (...) {
    return report_error(); // StudyError: 2, naming the file and the key
  }
  if (opt.resume && opt.force) {
    std::cerr << "bipedmc: --resume and --force exclude each other\n";
    return kExitBadInput;
  }
  if (opt.out.empty()) opt.out = std::filesystem::path(args.study).stem().string() + "_tune.h5";
  opt.progress = !args.quiet;
  try {
    check_output_path("--out", opt.out); // existing: --force or --resume, decided by run_tune
    check_output_path("--json", args.json, replace_if(opt.force));
    check_output_path("--write-study", args.write_study, replace_if(opt.force));
  } catch (...) {
    return report_error();
  }
  TuneSweep sweep;
  try {
    sweep = run_tune(study, study.tune, opt);
  } catch (...) {
    return report_run_error(args.study);
  }
  if (!sweep.complete) {
    std::cerr << "bipedmc: interrupted by signal " << sweep.signal << " with " << sweep.pending() << " of "
              << sweep.rows.size() << " simulations pending; " << opt.out
              << " keeps the finished ones, complete it with --resume\n";
    return 128 + (sweep.signal != 0 ? sweep.signal : 2);
  }
  print_table(std::cout, study, sweep);
  std::cout << "\n";
  print_summary(std::cout, study, sweep, opt.out);
  try {
    if (!args.json.empty()) write_json(args.json, study, sweep, opt.out);
    if (!args.write_study.empty() && sweep.recommendation.index >= 0) {
      write_recommended_study(args.write_study, study, sweep, opt.out);
      std::cout << "study           " << args.write_study << " (the base study with the recommended gains)\n";
    }
  } catch (...) {
    return report_error(); // OutputError: "cannot write <file>: <reason>"
  }
  if (sweep.recommendation.index < 0) {
    std::cerr << "bipedmc: " << sweep.recommendation.reason << "\n";
    return kExitRunFailed;
  }
  return kExitOk;
}

} // namespace

std::function<int()> add_tune_command(CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune", "Gain tuning: a grid or Latin hypercube of gain sets, each on the same perturbation samples");
  sub->add_option("study", args->study, "Tune study file (TOML with a [tune] section)")->required();
  sub->add_option("--out,-o", args->options.out, "Sweep file (default: <study stem>_tune.h5)");
  add_integer_option(sub, "--threads,-j", args->options.threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  add_integer_option(sub, "--gain-sets,-g", args->options.gain_sets, decltype(args->options.gain_sets){1},
                     std::numeric_limits<decltype(args->options.gain_sets)>::max(),
                     "Latin hypercube gain sets (default: the study's)");
  add_integer_option(sub, "--samples,-n", args->options.samples, decltype(args->options.samples){1},
                     std::numeric_limits<decltype(args->options.samples)>::max(),
                     "Common perturbation samples per gain set");
  sub->add_option("--json", args->json, "Also write the gain sets, objectives and recommendation as JSON");
  sub->add_option("--write-study", args->write_study, "Write the base study with the recommended gains");
  sub->add_flag("--resume", args->options.resume, "Complete an interrupted sweep file of the same study");
  sub->add_flag("--force", args->options.force,
                "Replace an existing sweep file (and --json, --write-study files)");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress output (the summary lines on stdout, the result, are still printed)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
