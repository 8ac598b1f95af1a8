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
#include <sstream>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_runner.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "cli/output_path.hpp"
#include "control/lyapunov_design.hpp"
#include "exec/errors.hpp"
#include "io/hdf5_file.hpp"
#include "io/simulation_writer.hpp"
#include "io/study_file.hpp"
#include "sim/implementation_metrics.hpp"
#include "sim/simulate.hpp"
#include "uq/sampling.hpp"

namespace bipedmc::cli {

namespace {

struct SimulateOptions {
  std::string study;
  std::string from;  ///< campaign file to replay from (--from)
  std::string worst; ///< objective of the stored worst point to replay (--worst)
  std::string out;
  long sample = -1; ///< replay this campaign sample instead of [perturbation]
  long samples = 0; ///< N of the campaign (LHS and corners depend on it)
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

/// The replay of a stored campaign sample or worst point: the study, seed and N from the file,
/// the 26 sampled values read from it (so the replay is that row, bit for bit).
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
  std::array<double, kNumSampled> v{};
  FactorValues factors = no_factors();
  std::string what;
  if (opt.sample >= 0) {
    if (opt.sample >= d.n) {
      std::cerr << "bipedmc: --sample " << opt.sample << " is outside the campaign's " << d.n << " samples\n";
      return kExitBadInput;
    }
    v = d.sample(opt.sample);
    factors = d.factor_values(opt.sample); // the stored values: the replay is the row, bit for bit
    what = "sample " + std::to_string(opt.sample);
  } else {
    const WorstCaseRun* best = nullptr;
    std::string names;
    if (d.worst_case) {
      for (const WorstCaseObjective& o : d.worst_case->objectives) {
        names += (names.empty() ? "" : ", ") + o.name;
        if (o.name != opt.worst) continue;
        for (const WorstCaseRun& r : o.runs)
          if (best == nullptr || r.best_value > best->best_value) best = &r;
      }
    }
    if (best == nullptr) {
      std::cerr << "bipedmc: " << opt.from << " has no searched worst point '" << opt.worst << "'"
                << (names.empty() ? std::string(" (no /worst_case: bipedmc search adds it)")
                                  : " (stored: " + names + ")")
                << "\n";
      return kExitBadInput;
    }
    v = best->best;
    // The search held the implementation factors at its start sample's (a corner: the study's).
    if (best->start_sample >= 0) factors = d.factor_values(best->start_sample);
    what = "worst " + opt.worst;
  }
  CampaignStudy study = d.study;
  // The sensing noise of campaign sample i (a worst point is no sample: index 0).
  SimulationResult result =
      simulate_sample(study, study.uncertainty, v, factors, nullptr,
                      SensingStream{d.id.seed, static_cast<std::uint64_t>(std::max(opt.sample, 0L))});
  const Scenario replayed = scenario_for_sample(study, study.uncertainty, v, factors);
  study.perturbation = replayed.perturbation; // the replay file records the sample's plant
  study.initial = replayed.initial;
  study.implementation = replayed.implementation; // and its implementation factors
  const std::string out =
      opt.out.empty() ? std::filesystem::path(opt.from).stem().string() + "_replay.h5" : opt.out;
  try {
    write_simulation(out, study, result);
    // Which campaign point this is (the file is complete before; these attributes are added).
    H5File f = H5File::open(out, H5File::Access::kReadWrite);
    H5Group root = f.root();
    root.write_string_attribute("replay_of", opt.from);
    root.write_string_attribute("replay_point", what);
    root.write_int_attribute("replay_sample", opt.sample);
    root.write_string_attribute("replay_worst", opt.worst);
    root.write_int_attribute("replay_samples", d.n);
    root.write_string_attribute("replay_seed", std::to_string(d.id.seed));
    root.write_string_attribute("replay_design", d.id.design);
    root.write_string_attribute("replay_study_hash", d.id.study_hash);
    root.write_doubles_attribute("replay_values", std::vector<double>(v.begin(), v.end()));
    if (!d.factor_ids.empty()) { // the sample's implementation factors, as stored in the campaign
      std::vector<std::string> names;
      std::vector<double> values;
      for (int id : d.factor_ids) {
        names.emplace_back(kFactorInfo[static_cast<size_t>(id)].name);
        values.push_back(factors[static_cast<size_t>(id)]);
      }
      root.write_strings_attribute("replay_factor_names", names);
      root.write_doubles_attribute("replay_factor_values", values);
    }
    f.flush();
  } catch (const OutputError&) {
    return report_error();
  } catch (...) {
    return report_error("cannot write " + out + ": ");
  }
  std::cout << "replay          " << what << " of " << opt.from << " (N = " << d.n << ", seed " << d.id.seed
            << ", study hash " << d.id.study_hash << ")\n";
  for (int id : d.factor_ids)
    if (!std::isnan(factors[static_cast<size_t>(id)]))
      std::cout << "factor          " << kFactorInfo[static_cast<size_t>(id)].name << " = "
                << format_number(factors[static_cast<size_t>(id)]) << " "
                << kFactorInfo[static_cast<size_t>(id)].unit << "\n";
  print_summary(result, out, study.implementation);
  return result.status == SimStatus::kOk ? kExitOk : kExitRunFailed;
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
  StudyConfig study;
  if (!load_study_or_report(opt.study, study)) return kExitBadInput;
  const std::string out =
      opt.out.empty() ? std::filesystem::path(opt.study).stem().string() + "_simulate.h5" : opt.out;
  try {
    check_output_path("--out", out);
  } catch (...) {
    return report_error();
  }
  SimulationResult result;
  try {
    if (opt.sample >= 0) {
      // Replay of campaign sample i: its 26 values are a pure function of (study, seed, N, i).
      // LHS and the corners design depend on N: without --samples the study's N could silently
      // replay another plant than the campaign's (the campaign may have run with --samples).
      const SamplingDesign design = study.campaign.design;
      if (opt.samples == 0 &&
          (design == SamplingDesign::kLatinHypercube || design == SamplingDesign::kCorners)) {
        std::cerr << "bipedmc: --sample with the " << to_string(design)
                  << " design needs --samples N (its points depend on N): give the campaign's N, or replay "
                     "from the file with --from CAMPAIGN.h5 --sample i\n";
        return kExitBadInput;
      }
      CampaignOptions campaign;
      campaign.samples = opt.samples;
      const long n = campaign_samples(study, campaign);
      if (opt.sample >= n) {
        std::cerr << "bipedmc: --sample " << opt.sample << " is outside the campaign's " << n << " samples\n";
        return kExitBadInput;
      }
      const Sampler sampler(study.campaign.design, study.uncertainty, n,
                            opt.seed_given ? opt.seed : study.campaign.seed);
      const auto v = sampler.sample(opt.sample);
      const FactorValues factors = sampler.factor_values(opt.sample);
      result = simulate_sample(study, study.uncertainty, v, factors, nullptr,
                               SensingStream{sampler.seed(), static_cast<std::uint64_t>(opt.sample)});
      const Scenario replayed = scenario_for_sample(study, study.uncertainty, v, factors);
      study.perturbation = replayed.perturbation; // the replay file records the sample's plant
      study.initial = replayed.initial;
      study.implementation = replayed.implementation; // and its implementation factors
    } else {
      result = simulate(study, SensingStream{opt.seed_given ? opt.seed : study.campaign.seed, 0});
    }
  } catch (const DesignError&) {
    return report_error(opt.study + ": controller design: ");
  } catch (...) {
    return report_error();
  }
  try {
    write_simulation(out, study, result);
  } catch (const OutputError&) {
    return report_error(); // "cannot write <out>: <reason>" already
  } catch (...) {
    return report_error("cannot write " + out + ": ");
  }
  print_summary(result, out, study.implementation);
  return result.status == SimStatus::kOk ? kExitOk : kExitRunFailed;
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
  add_integer_option(sub, "--sample", opt->sample, 0L, std::numeric_limits<long>::max(),
                     "Replay sample i of the study's campaign (its full time series)");
  add_integer_option(sub, "--samples,-n", opt->samples, 1L, std::numeric_limits<long>::max(),
                     "N of that campaign when it was run with --samples");
  add_integer_option(sub, "--seed", opt->seed, 0ULL, std::numeric_limits<unsigned long long>::max(),
                     "Seed of that campaign when it was run with --seed", [opt] { opt->seed_given = true; });
  return [opt] { return run_simulate(*opt); };
}

} // namespace bipedmc::cli
