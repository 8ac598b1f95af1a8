// bipedmc simulate STUDY [--out FILE]: one closed-loop DSP simulation written to HDF5.
// bipedmc simulate --from CAMPAIGN.h5 (--sample i | --worst NAME) [--out FILE]: the replay of a
// campaign sample or of a stored worst point, with the study, seed and N of the file itself.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "app/replay.hpp"
#include "base/errors.hpp"
#include "campaign/campaign_data.hpp"
#include "campaign/sample_metrics.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "control/lyapunov_design.hpp"
#include "exec/atomic_file.hpp"
#include "io/study_file.hpp"
#include "io/study_writer.hpp"
#include "sim/implementation_metrics.hpp"
#include "sim/simulate.hpp"

namespace bipedmc::cli {

namespace {

struct SimulateOptions {
  std::string study;
  std::string from;  ///< campaign file to replay from (--from)
  std::string worst; ///< objective of the stored worst point to replay (--worst)
  std::string out;
  std::string write_study; ///< with --from: the replayed point as a study file (--write-study)
  long sample = -1;        ///< replay this campaign sample instead of [perturbation]
  long samples = 0;        ///< N of the campaign (LHS and corners depend on it)
  bool seed_given = false;
  unsigned long long seed = 0;
};

/// "x_h 12 %, theta_3 3 %": the coordinates whose s left its boundary layer |s_i| <= eps_i
/// after first entering it (metric s_outside_fraction), "" when none did.
std::string boundary_layer_exits(const SimulationResult& r) {
  if (r.t.size() == 0) return "";
  SampleMetrics m;
  compute_metrics(r, m);
  std::ostringstream out;
  for (int i = 0; i < kNumCoords; ++i) {
    const double f = m.at(kSOutsideFraction, i);
    if (f > 0.0)
      out << (out.tellp() > 0 ? ", " : "") << kCoordNames[static_cast<size_t>(i)] << " " << 100.0 * f << " %";
  }
  return out.str();
}

/// The [implementation] effects of a non-ideal run and the metrics they make relevant.
void print_implementation_summary(const SimulationResult& r, const ImplementationConfig& impl) {
  std::cout << "implementation  ";
  if (impl.sampled()) {
    std::cout << "control " << impl.control_rate << " Hz (zero-order hold), delay " << impl.delay
              << " periods";
  } else {
    std::cout << "continuous-time law";
  }
  if (impl.actuator_lag > 0.0) std::cout << ", actuator lag " << impl.actuator_lag << " s";
  if (impl.rate_limit > 0.0) std::cout << ", rate limit " << impl.rate_limit << " N m/s";
  if (impl.ground_mu > 0.0) std::cout << ", ground mu " << impl.ground_mu;
  if (impl.joint_friction()) std::cout << ", joint friction";
  std::cout << "\n";
  std::cout << "torque TV [Nm]  " << torque_total_variation(r).transpose()
            << "  (total variation on the output grid, rear ankle .. front ankle)\n";
  if (impl.limited()) {
    std::cout << "torque limits   active at " << 100.0 * torque_limit_active_fraction(r, impl.torque_limit)
              << " % of the output times\n";
  }
}

void print_summary(const SimulationResult& r, const std::string& out, const ImplementationConfig& impl) {
  std::cout << std::setprecision(4);
  const std::string exits = boundary_layer_exits(r);
  std::cout << "status          " << to_string(r.status) << (r.message.empty() ? "" : ": " + r.message)
            << (exits.empty() ? "" : " (boundary layer left after the reaching phase)") << "\n";
  if (!exits.empty()) {
    std::cout << "boundary layer  s left |s_i| <= epsilon_i after first entering it: " << exits
              << " of the later output times; the tracking bound 2 epsilon/(e Lambda) does not hold there\n";
  }
  std::cout << "samples         " << r.t.size() << " (t = 0 .. " << (r.t.size() ? r.t[r.t.size() - 1] : 0.0)
            << " s), " << r.steps << " steps, " << r.rhs_evaluations << " rhs evaluations, "
            << r.wall_time * 1e3 << " ms\n";
  if (r.failure_row >= 0 && r.t.size() > 0)
    std::cout << "failure         the series end at t = " << r.t[r.t.size() - 1]
              << " s, the row showing the failure: the values below are up to it\n";
  if (r.t.size() > 0) {
    const Eigen::RowVectorXd emax = r.e.cwiseAbs().colwise().maxCoeff();
    const Eigen::RowVectorXd taumax = r.tau.cwiseAbs().colwise().maxCoeff();
    std::cout << "max |e|         x_h " << emax[kHipX] << " m, y_h " << emax[kHipY] << " m, theta_3 "
              << emax[kTrunk] << " rad\n";
    std::cout << "peak |tau| [Nm] " << taumax << "  (rear ankle .. front ankle)\n";
    std::cout << "mu required     " << r.mu_required.maxCoeff() << "  (CoM bound "
              << r.mu_com_bound.maxCoeff() << ", torque distribution " << to_string(r.controller.distribution)
              << ")\n";
    std::cout << "min normal [N]  rear " << r.grf_rear.col(1).minCoeff() << ", front "
              << r.grf_front.col(1).minCoeff() << "\n";
    if (!impl.ideal()) print_implementation_summary(r, impl);
  }
  std::cout << "alpha           " << r.controller.alpha.transpose() << " (nu of (20): " << r.nu.transpose()
            << ")\n";
  std::cout << "wrote           " << out << "\n";
}

/// Writes a replay and prints it (the factors of the point, then the simulation's summary).
int write_and_print(const Replay& r, const std::string& out) {
  try {
    write_replay(out, r);
  } catch (const OutputError&) {
    return report_error(); // "cannot write <out>: <reason>" already
  } catch (...) {
    return report_error("cannot write " + out + ": ");
  }
  if (!r.from.empty()) {
    std::cout << "replay          " << r.what << " of " << r.from << " (N = " << r.samples << ", seed "
              << r.seed << ", study hash " << r.study_hash << ")\n";
    for (int id : r.factor_ids)
      if (!std::isnan(r.factors[static_cast<size_t>(id)]))
        std::cout << "factor          " << kFactorInfo[static_cast<size_t>(id)].name << " = "
                  << format_number(r.factors[static_cast<size_t>(id)]) << " "
                  << kFactorInfo[static_cast<size_t>(id)].unit << "\n";
  }
  print_summary(r.result, out, r.study.implementation);
  return r.result.status == SimStatus::kOk ? kExitOk : kExitRunFailed;
}

/// The replay of a stored campaign sample or worst point (app/replay.hpp): the study, seed and N
/// from the file, the 26 sampled values read from it (so the replay is that row, bit for bit).
int run_replay(const SimulateOptions& opt) {
  if (!opt.study.empty() || opt.samples > 0 || opt.seed_given) {
    std::cerr << "bipedmc: --from reads the study, --samples and --seed from the campaign file: give none of "
                 "them\n";
    return kExitBadInput;
  }
  if ((opt.sample >= 0) == !opt.worst.empty()) {
    std::cerr << "bipedmc: --from needs exactly one of --sample i and --worst NAME\n";
    return kExitBadInput;
  }
  CampaignData d;
  try {
    d = load_campaign(opt.from);
  } catch (...) {
    return report_error("cannot replay from " + opt.from + ": ");
  }
  Replay r;
  try {
    r = replay_point(d, ReplayRequest{opt.sample, opt.worst});
  } catch (...) {
    return report_error("--from " + opt.from + ": ");
  }
  const int status = write_and_print(
      r, opt.out.empty() ? std::filesystem::path(opt.from).stem().string() + "_replay.h5" : opt.out);
  if (opt.write_study.empty() || (status != kExitOk && status != kExitRunFailed)) return status;
  // The point as a study of its own: its plant error, initial error and implementation, and the
  // campaign's seed, so that `bipedmc simulate FILE` runs it again (the sensing noise of stream
  // (seed, 0): the same run for a worst point and for sample 0, another noise for sample i > 0).
  StudyConfig point = r.study;
  point.campaign.seed = r.seed;
  const bool noisy = (point.implementation.noise_theta.array() > 0.0).any() ||
                     (point.implementation.noise_theta_dot.array() > 0.0).any();
  const bool same_noise = r.request.sample <= 0 || !noisy;
  std::string text;
  try {
    text = format_study_toml(point, "the " + r.what + " of " + r.from + " (N = " + std::to_string(r.samples) +
                                        ", seed " + std::to_string(r.seed) +
                                        "), written by bipedmc simulate --from --write-study" +
                                        (same_noise ? ""
                                                    : "; its sensing noise is stream (seed, 0), not the "
                                                      "sample's (seed, i)"));
  } catch (const std::invalid_argument& e) {
    std::cerr << "bipedmc: --write-study " << opt.write_study
              << ": this point cannot be written as a study: " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    write_text_file_atomically(opt.write_study, text, true);
  } catch (...) {
    return report_error();
  }
  std::cout << "wrote           " << opt.write_study << " (bipedmc simulate " << opt.write_study
            << " runs this point" << (same_noise ? "" : ", with another sensing noise") << ")\n";
  return status;
}

int run_simulate(const SimulateOptions& opt) {
  if (!opt.from.empty()) return run_replay(opt);
  if (opt.study.empty()) {
    std::cerr << "bipedmc: simulate needs a study file (or --from CAMPAIGN.h5)\n";
    return kExitBadInput;
  }
  if (!opt.worst.empty()) {
    std::cerr << "bipedmc: --worst replays a point stored in a campaign file: use it with --from\n";
    return kExitBadInput;
  }
  if (!opt.write_study.empty()) {
    std::cerr << "bipedmc: --write-study writes a replayed campaign point: use it with --from\n";
    return kExitBadInput;
  }
  StudyConfig study;
  if (!load_study_or_report(opt.study, study)) return kExitBadInput;
  const std::string out =
      opt.out.empty() ? std::filesystem::path(opt.study).stem().string() + "_simulate.h5" : opt.out;
  try {
    check_output_path("--out", out);
  } catch (...) {
    return report_error();
  }
  Replay r;
  try {
    if (opt.sample >= 0) {
      // Replay of campaign sample i of the study's campaign (N and seed from the options).
      r = replay_study_sample(study, opt.sample, opt.samples,
                              opt.seed_given ? std::optional<std::uint64_t>(opt.seed) : std::nullopt);
    } else {
      r = replay_study(study, opt.seed_given ? opt.seed : study.campaign.seed);
    }
  } catch (const DesignError&) {
    return report_error(opt.study + ": controller design: ");
  } catch (const UsageError&) {
    return report_error(opt.study + ": ");
  } catch (...) {
    return report_error();
  }
  return write_and_print(r, out);
}

} // namespace

std::function<int()> add_simulate_command(CLI::App& app) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sub =
      app.add_subcommand("simulate", "Simulate one closed-loop DSP with the study's perturbation");
  sub->add_option("study", opt->study, "Study file (TOML); not with --from");
  sub->add_option("--from", opt->from,
                  "Replay from this campaign file (its study, seed and N) with --sample i or --worst NAME");
  sub->add_option("--worst", opt->worst,
                  "With --from: replay the stored worst point of this objective (e.g. mu_required)");
  sub->add_option("--out,-o", opt->out, "Output HDF5 file (default: <study stem>_simulate.h5)");
  sub->add_option("--write-study", opt->write_study,
                  "With --from: also write the replayed point as a study file that `simulate` runs");
  add_integer_option(sub, "--sample", opt->sample, 0L, std::numeric_limits<long>::max(),
                     "Replay sample i of the study's campaign (its full time series)");
  add_integer_option(sub, "--samples,-n", opt->samples, 1L, std::numeric_limits<long>::max(),
                     "N of that campaign when it was run with --samples");
  add_integer_option(sub, "--seed", opt->seed, 0ULL, std::numeric_limits<unsigned long long>::max(),
                     "Seed of that campaign when it was run with --seed", [opt] { opt->seed_given = true; });
  return [opt] { return run_simulate(*opt); };
}

} // namespace bipedmc::cli
