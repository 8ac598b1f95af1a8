// The instruction set as a build option (CMake BIPEDMC_ISA, src/exec/build_info.hpp): every
// writer records the build's version and instruction set as root attributes (simulate,
// campaign, merge, tune, sensitivity); a resume of a campaign or tune file computed by a build
// of another instruction set, and a merge of shards of two instruction sets, are refused with a
// one-line message naming the file, the attribute and both values, and leave every file as it
// was; a file written before the attribute existed counts as generic.
//
// Another instruction set is simulated by rewriting the attribute of a file of this build (the
// test passes in a generic and in an x86-64-v3 build).  Campaigns are studies/paper.toml with 8
// samples a block, N = 8 or 16 (tests/campaign_test_util.hpp); the tune sweep is 3 x 4.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include "exec/build_info.hpp"
#include "io/build_attributes.hpp"
#include "tune/tune_sweep.hpp"

namespace bipedmc {
namespace {

/// The instruction set that is not this build's.
std::string other_isa() {
  return std::string(kBuildIsa) == "generic" ? "x86-64-v3" : "generic";
}

void set_isa(const std::string& file, const std::string& isa) {
  H5File f = H5File::open(file, H5File::Access::kReadWrite);
  f.root().write_string_attribute("isa", isa);
}

/// Removes the attribute isa, as in a file written before it existed.
void remove_isa(const std::string& file) {
  H5File f = H5File::open(file, H5File::Access::kReadWrite);
  ASSERT_GE(H5Adelete(f.root().id(), "isa"), 0) << file;
}

std::string isa_of(const std::string& file) {
  const H5File f = H5File::open(file);
  return f.root().has_attribute("isa") ? f.root().read_string_attribute("isa") : "(none)";
}

void expect_build_attributes(const std::string& file) {
  SCOPED_TRACE(file);
  const H5File f = H5File::open(file);
  ASSERT_TRUE(f.root().has_attribute("isa"));
  EXPECT_EQ(f.root().read_string_attribute("isa"), kBuildIsa);
  EXPECT_EQ(f.root().read_string_attribute("version"), kBuildVersion);
  EXPECT_EQ(f.root().read_string_attribute("commit"), build_commit());
  EXPECT_EQ(f.root().read_string_attribute("libraries"), build_libraries());
}

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

TEST(BuildIsa, IsOneOfTheOptionsAndTheVersionFlagSaysIt) {
  const std::string isa = kBuildIsa;
  EXPECT_TRUE(isa == "generic" || isa == "x86-64-v3") << isa;
  EXPECT_STREQ(kIsaOfUnrecordedFile, "generic");
  const Outcome o = finish(start({"--version"}, shared_dir() / "version"));
  EXPECT_EQ(o.exit_code, 0) << o.all();
  EXPECT_TRUE(contains(o.out, std::string("bipedmc ") + kBuildVersion + " (instruction set " + isa + ")"))
      << o.all();
  EXPECT_TRUE(contains(o.out, "\ncommit: " + build_commit() + "\n")) << o.all();
  EXPECT_TRUE(contains(o.out, "\nlibraries: " + build_libraries())) << o.all();
  // Every library the issue names, with a version number (not "unknown": CMake found each).
  for (const char* library : {"Eigen 3.", "Boost 1.", "HDF5 1.", "NLopt 2."})
    EXPECT_TRUE(contains(build_libraries(), library)) << build_libraries();
  const std::string commit = build_commit();
  EXPECT_TRUE(commit == "unknown" || commit.find_first_not_of("0123456789abcdef") >= 12) << commit;
#ifdef BIPEDMC_WITH_MPI
  EXPECT_TRUE(contains(build_libraries(), ", MPI 3.")) << build_libraries();
#else
  EXPECT_FALSE(contains(build_libraries(), "MPI")) << build_libraries();
#endif
}

class BuildIsaFiles : public CampaignTest {};

TEST_F(BuildIsaFiles, EveryWriterRecordsTheBuild) {
  const std::string paper = (fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml").string();
  const std::string sim = path("sim.h5");
  const Outcome s = run({"simulate", paper, "--out", sim});
  ASSERT_EQ(s.exit_code, 0) << s.all();
  expect_build_attributes(sim);

  const std::string study = study_file("paper_b8", paper_text());
  const std::string camp = path("campaign.h5");
  const Outcome c = run({"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--out", camp});
  ASSERT_EQ(c.exit_code, 0) << c.all();
  expect_build_attributes(camp);

  // Sobol' only, N = 4 at tolerances 1e-6: 4 x 22 simulations.
  const std::string sens_study =
      study_file("sensitivity_isa", with_key(with_key(paper_text(), "integrator", "abs_tol", "1e-6"),
                                             "integrator", "rel_tol", "1e-6"));
  const std::string sens = path("sensitivity.h5");
  const Outcome se = run({"sensitivity", sens_study, "-n", "4", "--morris", "0", "--bootstrap", "10", "-j",
                          "2", "-q", "--out", sens});
  ASSERT_EQ(se.exit_code, 0) << se.all();
  expect_build_attributes(sens);

  // The tune file, in process: 3 gain sets x 4 samples.
  const std::string tune_study =
      slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml") +
      "\n[tune]\nlambda_scale = [0.5, 2.0]\ngain_sets = 3\nsamples = 4\nseed = 5\n";
  const StudyConfig t = parse_study(tune_study, "isa_tune.toml");
  TuneOptions o;
  o.out = path("tune.h5");
  o.threads = 2;
  o.progress = false;
  ASSERT_TRUE(run_tune(t, t.tune, o).complete);
  expect_build_attributes(o.out);

  // A file without the attribute reads as generic.
  remove_isa(camp);
  const H5File f = H5File::open(camp);
  EXPECT_EQ(recorded_isa(f.root()), "generic");
  EXPECT_EQ(CampaignFile::open_read(camp).identity().isa, "generic");
}

TEST_F(BuildIsaFiles, ResumeRefusesAFileOfAnotherInstructionSet) {
  const std::string study = study_file("paper_b8", paper_text());
  const std::string file = path("other_isa.h5");
  const Args base{"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--out", file};
  ASSERT_EQ(run(base).exit_code, 0);
  set_isa(file, other_isa());
  {
    // Half of the samples pending, so that the resume would compute.
    H5File f = H5File::open(file, H5File::Access::kReadWrite);
    const std::vector<std::int64_t> pending(4, kStatusPending);
    f.root().open_dataset("samples/status").write_rows(4, pending.data(), 4, 1);
    f.root().write_int_attribute("complete", 0);
  }
  const std::string before = slurp(file);
  Args resume = base;
  resume.push_back("--resume");
  const Outcome o = run(resume);
  EXPECT_EQ(o.exit_code, 2) << o.all();
  const std::string want =
      file +
      " was computed by a bipedmc built for another instruction set (root attribute isa: " + other_isa() +
      " in the file, " + kBuildIsa + " in this build)";
  EXPECT_TRUE(contains(o.err, want)) << o.all();
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
  EXPECT_EQ(slurp(file), before) << "a refused resume must not touch the file";

  // The same file with this build's instruction set resumes: the four samples are computed.
  set_isa(file, kBuildIsa);
  const Outcome r = run(resume);
  EXPECT_EQ(r.exit_code, 0) << r.all();
  EXPECT_EQ(done_of(status_of(file)), 8);
}

TEST_F(BuildIsaFiles, SearchRefusesAFileOfAnotherInstructionSet) {
  // The search simulates corners and runs with this build: beside samples of another
  // instruction set they would not be the campaign's own.
  std::string text = paper_text();
  text = with_key(text, "campaign", "worst_case_starts", "1");
  text = with_key(text, "campaign", "worst_case_evaluations", "4");
  const std::string study = study_file("isa_search", text);
  const std::string file = path("other_isa_search.h5");
  ASSERT_EQ(run({"campaign", study, "--samples", "8", "--quiet", "--no-search", "--out", file}).exit_code, 0);
  set_isa(file, other_isa());
  const std::string before = slurp(file);
  const Outcome o = run({"search", file});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_TRUE(contains(
      o.err, file + " was computed by a bipedmc built for another instruction set (root attribute isa: " +
                 other_isa() + " in the file, " + kBuildIsa +
                 " in this build): its worst-case search would not be bit-identical; search it "
                 "with a BIPEDMC_ISA=" +
                 other_isa() + " build"))
      << o.all();
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
  EXPECT_EQ(slurp(file), before) << "a refused search must not touch the file";
  // With this build's instruction set the search runs and is stored.
  set_isa(file, kBuildIsa);
  EXPECT_EQ(run({"search", file}).exit_code, 0);
  EXPECT_TRUE(CampaignFile::open_read(file).has_worst_case());
}

TEST_F(BuildIsaFiles, AFileWithoutTheAttributeResumesAsGeneric) {
  const std::string study = study_file("paper_b8", paper_text());
  const fs::path reference = CampaignTest::reference(study, 8);
  const std::string file = path("before_isa.h5");
  fs::copy_file(reference, file);
  {
    H5File f = H5File::open(file, H5File::Access::kReadWrite);
    const std::vector<std::int64_t> pending(5, kStatusPending);
    f.root().open_dataset("samples/status").write_rows(3, pending.data(), 5, 1);
    f.root().write_int_attribute("complete", 0);
  }
  remove_isa(file);
  const Outcome o =
      run({"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--out", file, "--resume"});
  if (std::string(kBuildIsa) == "generic") {
    ASSERT_EQ(o.exit_code, 0) << o.all();
    expect_same_campaign(reference, file); // the five recomputed samples bit for bit
    EXPECT_EQ(isa_of(file), "(none)") << "a resume does not add the attribute";
  } else {
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_TRUE(contains(o.err, "isa: generic in the file, x86-64-v3 in this build")) << o.all();
  }
}

TEST_F(BuildIsaFiles, MergeRefusesShardsOfTwoInstructionSetsAndKeepsTheShardsOne) {
  const std::string study = study_file("paper_b8", paper_text());
  const std::string a = path("shard0.h5"), b = path("shard1.h5");
  const Args base{"campaign", study, "--samples", "16", "--threads", "2", "--quiet"};
  for (const auto& [shard, out] : {std::pair{"0/2", a}, std::pair{"1/2", b}}) {
    Args args = base;
    args.insert(args.end(), {"--shard", shard, "--out", out});
    const Outcome o = run(args);
    ASSERT_EQ(o.exit_code, 0) << o.all();
  }
  set_isa(b, other_isa());
  const std::string merged = path("merged.h5");
  const Outcome m = run({"merge", merged, a, b});
  EXPECT_EQ(m.exit_code, 2) << m.all();
  EXPECT_TRUE(
      contains(m.err, b + " and " + a +
                          " were computed by builds for different instruction sets (root attribute isa: " +
                          other_isa() + " in " + b + ", " + kBuildIsa + " in " + a + ")"))
      << m.all();
  EXPECT_EQ(std::count(m.err.begin(), m.err.end(), '\n'), 1) << "one line: " << m.err;
  EXPECT_FALSE(fs::exists(merged));

  // A file without the attribute merges with a generic one (and not with an x86-64-v3 one).
  remove_isa(b);
  const Outcome unrecorded = run({"merge", merged, a, b});
  EXPECT_EQ(unrecorded.exit_code, std::string(kBuildIsa) == "generic" ? 0 : 2) << unrecorded.all();
  fs::remove(merged);

  // Shards of one instruction set merge whatever this build's: the merge computes nothing, and
  // the merged file records theirs, so that this build then refuses to resume it -- and leaves
  // its worst-case search, which it would compute, to a build of theirs (said on stdout).
  set_isa(a, other_isa());
  set_isa(b, other_isa());
  const Outcome same = run({"merge", merged, a, b});
  ASSERT_EQ(same.exit_code, 0) << same.all();
  EXPECT_EQ(isa_of(merged), other_isa());
  EXPECT_EQ(done_of(status_of(merged)), 16);
  EXPECT_TRUE(contains(same.out, "search          not run: " + merged +
                                     " was computed by a bipedmc built for "
                                     "another instruction set"))
      << same.all();
  EXPECT_FALSE(CampaignFile::open_read(merged).has_worst_case());
  const Outcome resume = run({"campaign", study, "--samples", "16", "--quiet", "--out", merged, "--resume"});
  EXPECT_EQ(resume.exit_code, 2) << resume.all();
  EXPECT_TRUE(contains(resume.err, "root attribute isa: " + other_isa() + " in the file")) << resume.all();
}

TEST_F(BuildIsaFiles, TuneResumeRefusesASweepOfAnotherInstructionSet) {
  const std::string text = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml") +
                           "\n[tune]\nlambda_scale = [0.5, 2.0]\ngain_sets = 3\nsamples = 4\nseed = 5\n";
  const StudyConfig study = parse_study(text, "isa_tune.toml");
  TuneOptions o;
  o.out = path("tune.h5");
  o.threads = 2;
  o.progress = false;
  const TuneSweep full = run_tune(study, study.tune, o);
  ASSERT_TRUE(full.complete);
  set_isa(o.out, other_isa());
  const std::string before = slurp(o.out);
  TuneOptions resume = o;
  resume.resume = true;
  try {
    run_tune(study, study.tune, resume);
    ADD_FAILURE() << "the resume of a sweep of another instruction set must be refused";
  } catch (const CampaignMismatch& e) {
    EXPECT_TRUE(contains(e.what(), o.out +
                                       " was computed by a bipedmc built for another instruction set (root "
                                       "attribute isa: " +
                                       other_isa() + " in the file, " + kBuildIsa + " in this build)"))
        << e.what();
  }
  EXPECT_EQ(slurp(o.out), before);
  // Without the attribute (a sweep written before it existed): generic.
  remove_isa(o.out);
  if (std::string(kBuildIsa) == "generic") {
    const TuneSweep again = run_tune(study, study.tune, resume);
    EXPECT_TRUE(again.complete);
    EXPECT_EQ(again.computed, 0);
    expect_build_attributes(o.out); // rewritten by this build
  } else {
    EXPECT_THROW(run_tune(study, study.tune, resume), CampaignMismatch);
  }
}

} // namespace
} // namespace bipedmc
