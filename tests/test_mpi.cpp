// Campaigns across MPI ranks: `mpirun -n 2 bipedmc campaign` writes the file a single
// process writes, bit for bit (every dataset but /metrics/wall_time), and a multi-rank run
// killed at a random moment and resumed (with 2 ranks or with 1) gives the same file.
// Skipped when the build has no MPI (BIPEDMC_MPIEXEC undefined).
#include "campaign_test_util.hpp"

namespace bipedmc {
namespace {

#ifdef BIPEDMC_MPIEXEC
/// mpirun with what Open MPI needs here: root is allowed, 2 ranks on 2 cores (or fewer).
Args mpirun(int ranks) {
  return {BIPEDMC_MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-n", std::to_string(ranks)};
}
#endif

class MpiCampaign : public CampaignTest {
protected:
  void SetUp() override {
#ifndef BIPEDMC_MPIEXEC
    GTEST_SKIP() << "built without MPI";
#endif
    CampaignTest::SetUp();
  }
#ifdef BIPEDMC_MPIEXEC
  Outcome run_mpi(int ranks, const Args& args) {
    return finish(bipedmc::start(args, dir_ / ("mpi" + std::to_string(++runs_)), mpirun(ranks)));
  }
  Child start_mpi(int ranks, const Args& args) {
    return bipedmc::start(args, dir_ / ("mpi" + std::to_string(++runs_)), mpirun(ranks));
  }
#endif
};

TEST_F(MpiCampaign, TwoRanksWriteTheSingleProcessFile) {
#ifdef BIPEDMC_MPIEXEC
  const std::string study = study_file("paper_b8", paper_text());
  const fs::path expected = reference(study, 60);
  const std::string out = path("mpi.h5");
  const Outcome o =
      run_mpi(2, {"campaign", study, "--samples", "60", "--threads", "1", "--quiet", "--out", out});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.out.find("60 of 60 done"), std::string::npos) << o.all();
  expect_same_campaign(expected, out);
#endif
}

TEST_F(MpiCampaign, KilledMultiRankRunResumesToTheUninterruptedFile) {
#ifdef BIPEDMC_MPIEXEC
  const std::string study = study_file("paper_b8", paper_text());
  const fs::path expected = reference(study, 96);
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> delay(0.8, 2.5); // mpirun itself needs ~0.3 s to start
  for (int ranks_resume : {2, 1}) {
    const std::string out = path("killed_" + std::to_string(ranks_resume) + ".h5");
    const Args args{"campaign", study, "--samples", "96", "--threads", "1", "--quiet", "--out", out};
    Args first = args;
    first.push_back("--force");
    const Child c = start_mpi(2, first);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay(rng)));
    kill_group(c); // mpirun and both ranks at once
    if (fs::exists(out)) {
      expect_rows_of(expected, out); // every finished sample kept, identical
      Args resume = args;
      resume.push_back("--resume");
      const Outcome o = ranks_resume > 1 ? run_mpi(ranks_resume, resume) : run(resume);
      ASSERT_EQ(o.exit_code, 0) << o.all();
      expect_same_campaign(expected, out);
    } else {
      // Killed before the file was renamed into place: a fresh run is the only way on.
      const Outcome o = run_mpi(2, first);
      ASSERT_EQ(o.exit_code, 0) << o.all();
      expect_same_campaign(expected, out);
    }
  }
#endif
}

} // namespace
} // namespace bipedmc
