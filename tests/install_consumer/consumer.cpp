// consumer STUDY.toml: one closed-loop DSP simulation of the study through the installed
// bipedmc::sim, as `bipedmc simulate STUDY` runs it (the sensing stream of the study's seed,
// sample 0).  Prints "status ROWS MAX_ABS_E_XH" with 17 digits, exit 0 when the run ended ok.
#include <cstdio>
#include <exception>

#include "exec/build_info.hpp"
#include "io/study_file.hpp"
#include "sim/simulate.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer STUDY.toml\n");
    return 2;
  }
  try {
    const bipedmc::StudyConfig study = bipedmc::load_study(argv[1]);
    const bipedmc::SimulationResult r =
        bipedmc::simulate(study, bipedmc::SensingStream{study.campaign.seed, 0});
    std::printf("%d %ld %.17g\n", static_cast<int>(r.status), static_cast<long>(r.t.size()),
                r.e.col(0).cwiseAbs().maxCoeff());
    std::fprintf(stderr, "bipedmc %s (%s)\n", bipedmc::kBuildVersion, bipedmc::kBuildIsa);
    return r.status == bipedmc::SimStatus::kOk ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 2;
  }
}
