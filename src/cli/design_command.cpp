// bipedmc design STUDY [--output OUT.toml] [--json OUT.json] [--threads N]: worst-case eta and K_min
// over the study's uncertainty box, sigma and alpha from (20)-(21) (src/design/README.md).
// Exit status 0 designed, 2 bad study or refusal (the reason on stderr), 3 an output not written.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "base/errors.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "control/lyapunov_design.hpp"
#include "design/gain_design.hpp"
#include "design/sampled_data_bound.hpp"
#include "exec/atomic_file.hpp"
#include "exec/build_info.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"

namespace bipedmc::cli {

namespace {

struct DesignArgs {
  std::string study, output, json;
  bool force = false; ///< replace an existing --output or --json file
  int threads = 0;    ///< 0: campaign.threads of the study (0 there: all cores)
};

/// The command line that reproduces this run, for the header of the written study.
std::string command_line(const DesignArgs& a) {
  std::string cmd = "bipedmc design " + a.study;
  if (!a.output.empty()) cmd += " --output " + a.output;
  if (!a.json.empty()) cmd += " --json " + a.json;
  if (a.threads > 0) cmd += " --threads " + std::to_string(a.threads);
  return cmd;
}

template <int N> std::string row(const Eigen::Matrix<double, N, 1>& v, int width = 11) {
  std::ostringstream out;
  out << std::setprecision(5);
  for (int i = 0; i < N; ++i)
    out << std::setw(width) << v[i];
  return out.str();
}

template <int N> nlohmann::ordered_json array(const Eigen::Matrix<double, N, 1>& v) {
  auto a = nlohmann::ordered_json::array();
  for (int i = 0; i < N; ++i)
    a.push_back(v[i]);
  return a;
}

void print_table(const StudyConfig& study, const GainDesignResult& r, const Vec3& study_nu) {
  const DesignConfig& d = study.design;
  const ControllerConfig& c = study.controller;
  std::cout << std::setprecision(5);
  std::cout << "design          " << study.source_path << " (" << study.name << "): box "
            << to_string(study.uncertainty.mode) << ", " << to_string(study.uncertainty.side) << "\n";
  std::cout << "evaluated       " << r.samples << " box samples (" << to_string(study.campaign.design)
            << ", seed " << study.campaign.seed << ") x " << r.reference_points
            << " reference times, compass search " << d.worst_case_evaluations << " evaluations per target; "
            << r.evaluations << " box points, " << r.threads << (r.threads == 1 ? " thread, " : " threads, ")
            << std::setprecision(3) << r.wall_time << " s\n\n"
            << std::setprecision(5);

  std::cout << "worst case over the box      sampled  (sample)     searched   search raised it by\n";
  for (int q = 0; q < kNumDesignTargets; ++q) {
    const DesignWorstCase& w = r.worst[static_cast<size_t>(q)];
    const double raise = w.sampled != 0.0 ? (w.searched - w.sampled) / std::fabs(w.sampled) * 100.0 : 0.0;
    std::ostringstream name;
    name << design_target_name(q) << " [" << design_target_unit(q) << "]";
    std::cout << std::left << std::setw(27) << name.str() << std::right << std::setw(10) << w.sampled << "  ("
              << std::setw(6) << w.sample << ")  " << std::setw(11) << w.searched << "   "
              << (q == kTargetKMin ? "-" : "+") << std::setprecision(3) << std::fabs(raise) << " %"
              << std::setprecision(5) << " (" << w.evaluations << " evaluations, t = " << w.time << " s)\n";
  }
  std::cout << "\n";

  std::cout << "designed gains             link/coord:  1 / x_h    2 / y_h  3 / theta_3      4          5\n";
  std::cout << "eta [N m]                 " << row(r.eta) << "   = " << d.eta_margin
            << " x worst |Delta_D|\n";
  std::cout << "K_min [-]                 " << std::setw(11) << r.k_min << "   = " << d.k_min_margin
            << " x worst min_i K_ii" << (r.k_min != r.k_min_raw ? " (clamped to 2)" : "") << "\n";
  std::cout << "(|C_hat| eta) worst       " << row(r.C_eta) << "   [m/s^2, m/s^2, rad/s^2]\n";
  if (r.sensing.sensing)
    std::cout << "sensing adds (20)         " << row(r.sensing.disturbance)
              << "   [m/s^2, m/s^2, rad/s^2] to the disturbance: theta_dot error <= ["
              << r.sensing.theta_dot.transpose() << "] rad/s, s error <= [" << r.sensing.s.transpose()
              << "] < epsilon (src/design/README.md, \"Sensing\")\n";
  std::cout << "sigma                     " << row(r.sigma) << "   "
            << (r.sigma_kept ? "kept from [controller] (keep_sigma)"
                             : "(20) with max nu = nu_target = " + format_toml_float(d.nu_target))
            << "\n";
  std::cout << "nu of (20)                " << row(r.nu) << "\n";
  std::cout << "coupling neglected by (20)" << row(r.coupling)
            << "   sum_j!=i max|K_ij| g_j / (K_min g_i), g = |C_hat| eta + sigma\n";
  // (20) takes K diagonal: the argument holds for row i only while nu_i + coupling_i < 1, since
  // the other rows' switching terms can push s_i outward by up to coupling_i of its own term
  // (src/design/README.md).
  std::string voided;
  for (int i = 0; i < kNumCoords; ++i) {
    if (!(r.nu[i] + r.coupling[i] >= 1.0)) continue;
    std::ostringstream row_text;
    row_text << std::setprecision(3) << kCoordNames[static_cast<size_t>(i)] << " (" << r.nu[i] << " + "
             << r.coupling[i] << ")";
    voided += (voided.empty() ? "" : ", ") + row_text.str();
  }
  if (!voided.empty())
    std::cout
        << "warning         nu + coupling >= 1 for " << voided
        << ": the coupling (20) neglects exceeds 1 - nu, so its scalar argument does not hold for these "
           "rows (the other rows' switching terms can push s out of the boundary layer) and the designed "
           "alpha is no guarantee there: lower nu_target, or check the design in a campaign "
           "(nu_realized, alpha_margin)\n";
  std::cout << "alpha                     " << row(r.alpha) << "   = " << c.alpha_safety
            << " x (21) with epsilon = [" << c.epsilon.transpose() << "] [s/m, s/m, s/rad]";
  for (int i = 0; i < kNumCoords; ++i)
    if (r.alpha_kept[static_cast<size_t>(i)])
      std::cout << "; nu = 0 for " << kCoordNames[static_cast<size_t>(i)] << ": alpha kept";
  std::cout << "\n";
  const SampledDataBound b = sampled_data_bound(r, r.controller, study.implementation);
  std::cout << "fast modes [1/s]          " << row(b.lambda)
            << "   K_ii,max alpha_i (|C_hat| eta + sigma)_i: the boundary layer's slope\n";
  std::cout << "sampled-data control      needs f_c >= " << b.min_control_rate << " Hz (h lambda < "
            << b.limit << ", zero-order hold"
            << (study.implementation.delay > 0.0 ? " with the study's delay" : "")
            << "; an estimate, src/design/README.md)";
  if (b.sampled) std::cout << "; the study's " << study.implementation.control_rate << " Hz holds";
  std::cout << "\n\n";

  std::cout << "the study's own [controller]\n";
  std::cout << "eta [N m]                 " << row(c.eta) << "   ";
  bool covers = true;
  for (int k = 0; k < kNumLinks; ++k) {
    const double worst = r.worst[static_cast<size_t>(kTargetDeltaD + k)].searched;
    if (c.eta[k] < worst) {
      std::cout << (covers ? "does NOT cover the box: " : ", ") << kLinkNames[static_cast<size_t>(k)] << " "
                << c.eta[k] << " < " << worst;
      covers = false;
    }
  }
  if (covers) std::cout << "covers every worst |Delta_D,k|";
  std::cout << "\nK_min [-]                 " << std::setw(11) << c.k_min << "   "
            << (c.k_min <= r.worst[kTargetKMin].searched
                    ? "<= worst min_i K_ii (a valid lower bound)"
                    : "> worst min_i K_ii (NOT a lower bound over the box)")
            << "\n";
  std::cout << "sigma                     " << row(c.sigma) << "\n";
  std::cout << "nu of (20) over samples   " << row(study_nu) << "\n";
}

nlohmann::ordered_json to_json(const StudyConfig& study, const GainDesignResult& r, const Vec3& study_nu) {
  nlohmann::ordered_json j;
  j["study"] = study.source_path;
  j["samples"] = r.samples;
  j["reference_points"] = r.reference_points;
  j["worst_case_evaluations"] = study.design.worst_case_evaluations;
  j["evaluations"] = r.evaluations;
  j["design"] = {{"eta", array(r.eta)},        {"k_min", r.k_min},
                 {"sigma", array(r.sigma)},    {"nu", array(r.nu)},
                 {"alpha", array(r.alpha)},    {"C_eta", array(r.C_eta)},
                 {"sigma_kept", r.sigma_kept}, {"k_min_unclamped", r.k_min_raw}};
  auto worst = nlohmann::ordered_json::object();
  for (int q = 0; q < kNumDesignTargets; ++q) {
    const DesignWorstCase& w = r.worst[static_cast<size_t>(q)];
    worst[design_target_name(q)] = {
        {"unit", design_target_unit(q)}, {"sampled", w.sampled}, {"sample", w.sample},
        {"searched", w.searched},        {"time", w.time},       {"search_evaluations", w.evaluations}};
    const RelativeErrors at = relative_errors_of(w.at);
    worst[design_target_name(q)]["at"] = {
        {"m", array(at.m)}, {"I", array(at.I)}, {"l", array(at.l)}, {"d", array(at.d)}};
  }
  j["worst_cases"] = worst;
  j["coupling"] = array(r.coupling);
  {
    nlohmann::ordered_json voids = nlohmann::ordered_json::array();
    for (int i = 0; i < kNumCoords; ++i)
      voids.push_back(r.nu[i] + r.coupling[i] >= 1.0);
    j["coupling_voids_20"] = voids; // nu_i + coupling_i >= 1: the scalar argument of (20) fails for row i
  }
  j["sensing"] = {{"sensing", r.sensing.sensing},
                  {"theta_error", array(r.sensing.theta)},
                  {"theta_dot_error", array(r.sensing.theta_dot)},
                  {"theta_dot_quantization", array(r.sensing.theta_dot_quantization)},
                  {"theta_dot_noise", array(r.sensing.theta_dot_noise)},
                  {"theta_dot_lag", array(r.sensing.theta_dot_lag)},
                  {"filter_gain", r.sensing.filter_gain},
                  {"s_error", array(r.sensing.s)},
                  {"disturbance", array(r.sensing.disturbance)}};
  const SampledDataBound b = sampled_data_bound(r, r.controller, study.implementation);
  j["sampled_data"] = {{"lambda", array(b.lambda)},
                       {"stability_limit", b.limit},
                       {"min_rate_hz", array(b.min_rate)},
                       {"min_control_rate_hz", b.min_control_rate},
                       {"control_rate_hz", study.implementation.control_rate},
                       {"delay_periods", study.implementation.delay}};
  const ControllerConfig& c = study.controller;
  j["study_controller"] = {{"eta", array(c.eta)},
                           {"k_min", c.k_min},
                           {"sigma", array(c.sigma)},
                           {"nu_over_samples", array(study_nu)}};
  return j;
}

/// The design, printed and written.  Throws DesignRefused / DesignError (refusals of the study),
/// RefusalError (a designed value a study file cannot hold), OutputError (a file not written).
int design_and_write(const DesignArgs& args, const StudyConfig& study) {
  const int threads = args.threads > 0 ? args.threads : study.campaign.threads;
  const GainDesignResult r = design_gains(study, study.design, threads);
  const Vec3 study_nu = max_nu_over_samples(study, study.design, study.controller, threads);
  std::string toml;
  if (!args.output.empty()) {
    StudyConfig designed = study;
    designed.controller = r.controller;
    try {
      const std::string header =
          std::string("Generated by bipedmc ") + kBuildVersion + " design from " + args.study +
          ":\n[controller] eta, k_min, sigma and alpha designed over the [uncertainty] box "
          "by (20)-(21),\nalpha_from_epsilon = false (src/design/README.md).\nCommand: " +
          command_line(args);
      toml = format_study_toml(designed, header);
    } catch (const std::invalid_argument& e) {
      // format_study_toml refuses a value a study file cannot hold (a non-finite gain).
      throw RefusalError(args.study + ": cannot write the designed study: " + e.what());
    }
  }
  print_table(study, r, study_nu);
  if (!args.output.empty()) {
    write_text_file_atomically(args.output, toml, true);
    std::cout << "\nwrote           " << args.output << "\n";
  }
  if (!args.json.empty()) {
    write_text_file_atomically(args.json, to_json(study, r, study_nu).dump(2) + "\n", true);
    std::cout << (args.output.empty() ? "\n" : "") << "wrote           " << args.json << "\n";
  }
  return kExitOk;
}

int run(const DesignArgs& args) {
  StudyConfig study;
  if (!load_study_or_report(args.study, study)) return kExitBadInput;
  try {
    check_output_path("--output", args.output, replace_if(args.force));
    check_output_path("--json", args.json, replace_if(args.force));
    return design_and_write(args, study);
  } catch (const DesignRefused&) {
    return report_error(args.study + ": design refused: ");
  } catch (const DesignError&) {
    return report_error(args.study + ": design refused: ");
  } catch (...) {
    return report_error(); // RefusalError and OutputError name the file themselves
  }
}

} // namespace

std::function<int()> add_design_command(CLI::App& app) {
  auto args = std::make_shared<DesignArgs>();
  CLI::App* sub = app.add_subcommand(
      "design", "Worst-case eta and K_min over the study's uncertainty box, sigma and alpha from (20)-(21)");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  sub->add_option("--output,-o", args->output,
                  "Write the study with the designed [controller] gains to this TOML file");
  sub->add_option("--json", args->json, "Also write the design as JSON to this file");
  sub->add_flag("--force", args->force, "Replace an existing --output or --json file");
  add_integer_option(sub, "--threads", args->threads, 0, kMaxThreads,
                     "OpenMP threads (default: campaign.threads; 0 there: all cores)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
