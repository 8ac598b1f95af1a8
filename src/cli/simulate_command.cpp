// bipedmc simulate STUDY [--out FILE]: one closed-loop DSP simulation written to HDF5.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "control/lyapunov_design.hpp"
#include "io/simulation_writer.hpp"
#include "io/study_file.hpp"
#include "sim/simulate.hpp"

namespace bipedmc::cli {

namespace {

struct SimulateOptions {
  std::string study;
  std::string out;
};

void print_summary(const SimulationResult& r, const std::string& out) {
  std::cout << std::setprecision(4);
  std::cout << "status          " << to_string(r.status) << (r.message.empty() ? "" : ": " + r.message) << "\n";
  std::cout << "samples         " << r.t.size() << " (t = 0 .. " << (r.t.size() ? r.t[r.t.size() - 1] : 0.0)
            << " s), " << r.steps << " steps, " << r.rhs_evaluations << " rhs evaluations, " << r.wall_time * 1e3
            << " ms\n";
  if (r.t.size() > 0) {
    const Eigen::RowVectorXd emax = r.e.cwiseAbs().colwise().maxCoeff();
    const Eigen::RowVectorXd taumax = r.tau.cwiseAbs().colwise().maxCoeff();
    std::cout << "max |e|         x_h " << emax[kHipX] << " m, y_h " << emax[kHipY] << " m, theta_3 " << emax[kTrunk]
              << " rad\n";
    std::cout << "peak |tau| [Nm] " << taumax << "  (rear ankle .. front ankle)\n";
    std::cout << "mu required     " << r.mu_required.maxCoeff() << "\n";
    std::cout << "min normal [N]  rear " << r.grf_rear.col(1).minCoeff() << ", front " << r.grf_front.col(1).minCoeff()
              << "\n";
  }
  std::cout << "alpha           " << r.controller.alpha.transpose() << " (nu of (20): " << r.nu.transpose() << ")\n";
  std::cout << "wrote           " << out << "\n";
}

int run_simulate(const SimulateOptions& opt) {
  StudyConfig study;
  try {
    study = load_study(opt.study);
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << e.what() << "\n";
    return kExitBadInput;
  }
  const std::string out =
      opt.out.empty() ? std::filesystem::path(opt.study).stem().string() + "_simulate.h5" : opt.out;
  SimulationResult result;
  try {
    result = simulate(study);
  } catch (const DesignError& e) {
    std::cerr << "bipedmc: " << opt.study << ": controller design: " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    write_simulation(out, study, result);
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: cannot write " << out << ": " << e.what() << "\n";
    return kExitIoError;
  }
  print_summary(result, out);
  return result.status == SimStatus::kOk ? kExitOk : kExitRunFailed;
}

} // namespace

std::function<int()> add_simulate_command(CLI::App& app) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("simulate", "Simulate one closed-loop DSP with the study's perturbation");
  sub->add_option("study", opt->study, "Study file (TOML)")->required();
  sub->add_option("--out,-o", opt->out, "Output HDF5 file (default: <study stem>_simulate.h5)");
  return [opt] { return run_simulate(*opt); };
}

} // namespace bipedmc::cli
