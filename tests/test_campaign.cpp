// `bipedmc campaign` and `bipedmc merge` end to end: every dataset of a campaign file (but
// /metrics/wall_time) is bit-identical whatever the thread count, shard split, SIGKILL /
// SIGTERM / SIGINT and --resume; refusals leave files byte for byte untouched; failed samples
// are recorded with their reason; `simulate --sample i` replays sample i exactly; progress
// goes to stderr as plain lines unless --quiet.
//
// The binary runs as a child process (posix_spawn, stdout and stderr to files) so that it can
// be signalled.  Studies are studies/paper.toml with `[campaign] block = 8` (and a few keys
// changed), N small: one paper sample costs ~25-40 ms of one core.
#include <nlohmann/json.hpp>

#include "campaign/campaign_data.hpp"
#include "campaign_test_util.hpp"

namespace bipedmc {
namespace {

std::string paper_study() {
  return study_file("paper_b8", paper_text());
}

TEST(CampaignStudyVariants, ChangeOnlyTheirKeys) {
  const StudyConfig paper =
      parse_study(slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml"), "paper");
  const StudyConfig b8 = parse_study(paper_text(), "paper_b8");
  EXPECT_EQ(b8.campaign.block, 8);
  EXPECT_EQ(b8.campaign.design, SamplingDesign::kLatinHypercube);
  EXPECT_EQ(b8.campaign.seed, paper.campaign.seed);
  EXPECT_EQ(b8.uncertainty.side, BoundSide::kOneSided);
  const StudyConfig f = parse_study(failing_text(), "failing");
  EXPECT_EQ(f.campaign.block, 8);
  EXPECT_EQ(f.campaign.design, SamplingDesign::kRandom);
  EXPECT_EQ(f.uncertainty.mode, UncertaintyMode::kPlantVariation);
  EXPECT_EQ(f.uncertainty.side, BoundSide::kSymmetric);
  EXPECT_EQ(f.uncertainty.bound.l, Vec5::Constant(0.3));
  EXPECT_EQ(f.uncertainty.bound.m, paper.uncertainty.bound.m);
  EXPECT_EQ(f.perturbation.errors.l, paper.perturbation.errors.l) << "[perturbation] l must stay";
  const StudyConfig added = parse_study(with_key(paper_text(), "initial", "p_error", "0.001"), "added");
  EXPECT_EQ(added.initial.p_error, Vec3::Constant(0.001));
}

/// The failure messages `check` reports (intercepted: they do not fail the test).
template <class Check> std::vector<std::string> failures_of(Check check) {
  ::testing::TestPartResultArray results;
  {
    const ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    check();
  }
  std::vector<std::string> messages;
  for (int k = 0; k < results.size(); ++k)
    messages.emplace_back(results.GetTestPartResult(k).message());
  return messages;
}

bool mentions(const std::vector<std::string>& messages, const std::string& what) {
  return std::any_of(messages.begin(), messages.end(),
                     [&](const std::string& m) { return m.find(what) != std::string::npos; });
}

TEST_F(CampaignTest, TheComparisonsSeeAnotherSeed) {
  // The checks the other tests rely on do fail for two different campaigns.
  const std::string study = paper_study();
  const std::string a = path("a.h5"), b = path("b.h5");
  ASSERT_EQ(run({"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--out", a}).exit_code, 0);
  ASSERT_EQ(run({"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--seed", "3", "--out", b})
                .exit_code,
            0);
  EXPECT_TRUE(failures_of([&] { expect_same_campaign(a, a); }).empty());
  const auto same = failures_of([&] { expect_same_campaign(a, b); });
  EXPECT_TRUE(mentions(same, "/samples/perturbation differs first at row 0"))
      << ::testing::PrintToString(same);
  EXPECT_TRUE(mentions(same, "/metrics/max_abs_e differs")) << ::testing::PrintToString(same);
  EXPECT_TRUE(mentions(same, "root attribute seed")) << ::testing::PrintToString(same);
  EXPECT_FALSE(mentions(same, "wall_time")) << ::testing::PrintToString(same);
  const auto rows = failures_of([&] { expect_rows_of(a, b); });
  EXPECT_TRUE(mentions(rows, "/samples/perturbation row 0")) << ::testing::PrintToString(rows);
  EXPECT_TRUE(mentions(rows, "/metrics/max_abs_e row 0")) << ::testing::PrintToString(rows);
}

// ---------------------------------------------------------------------------------------
// 1 + 2. Threads and shards, for every sampling design

class CampaignDesign : public CampaignTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(CampaignDesign, ThreadsAndShardsGiveTheSameFile) {
  // N = 44: blocks of 8, the last one partial (4 samples); shard 0 gets blocks 0, 2, 4.
  const std::string design = GetParam();
  const std::string study =
      study_file("paper_b8_" + design, with_key(paper_text(), "campaign", "design", "\"" + design + "\""));
  const long n = 44, block = 8;
  const Args base{"campaign", study, "--samples", std::to_string(n), "--quiet"};
  auto with = [&](Args extra) {
    Args a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };

  const std::string one = path("threads1.h5"), two = path("threads2.h5");
  const Outcome r1 = run(with({"--threads", "1", "--out", one}));
  ASSERT_EQ(r1.exit_code, 0) << r1.all();
  const Outcome r2 = run(with({"--threads", "2", "--out", two}));
  ASSERT_EQ(r2.exit_code, 0) << r2.all();
  expect_same_campaign(one, two);
  {
    const H5File f = H5File::open(one);
    EXPECT_EQ(f.root().read_int_attribute("complete"), 1);
    EXPECT_EQ(f.root().read_string_attribute("design"), design);
    EXPECT_EQ(f.root().read_int_attribute("samples"), n);
  }

  // The two shards run side by side, one thread each.
  const std::string s0 = path("shard0.h5"), s1 = path("shard1.h5");
  const Child c0 = start(with({"--threads", "1", "--shard", "0/2", "--out", s0}));
  const Child c1 = start(with({"--threads", "1", "--shard", "1/2", "--out", s1}));
  const Outcome o0 = finish(c0), o1 = finish(c1);
  ASSERT_EQ(o0.exit_code, 0) << o0.all();
  ASSERT_EQ(o1.exit_code, 0) << o1.all();
  for (int k = 0; k < 2; ++k) {
    const std::string& s = k == 0 ? s0 : s1;
    SCOPED_TRACE(s);
    const std::vector<std::int64_t> status = status_of(s);
    ASSERT_EQ(static_cast<long>(status.size()), n);
    for (long i = 0; i < n; ++i) {
      EXPECT_EQ(status[static_cast<size_t>(i)] != -1, (i / block) % 2 == k)
          << "sample " << i << " of shard " << k;
    }
    const H5File f = H5File::open(s);
    EXPECT_EQ(f.root().read_string_attribute("shard"), std::to_string(k) + "/2");
    EXPECT_EQ(f.root().read_int_attribute("complete"), 0);
  }
  expect_rows_of(one, s0);
  expect_rows_of(one, s1);

  const std::string merged = path("merged.h5");
  const Outcome m = run({"merge", merged, s0, s1});
  ASSERT_EQ(m.exit_code, 0) << m.all();
  EXPECT_NE(m.out.find("44 of 44"), std::string::npos) << m.all();
  expect_same_campaign(one, merged);

  // One shard alone merges into a partial campaign (exit 1), rows of that shard only.
  const std::string half = path("half.h5");
  const Outcome h = run({"merge", half, s1});
  EXPECT_EQ(h.exit_code, 1) << h.all();
  EXPECT_NE(h.out.find("20 of 44"), std::string::npos) << h.all();
  expect_rows_of(one, half);
}

INSTANTIATE_TEST_SUITE_P(Designs, CampaignDesign, ::testing::Values("random", "lhs", "sobol", "corners"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param);
                         });

TEST_F(CampaignTest, ResumeKeepsTheShardItWasStartedWith) {
  const std::string study = paper_study();
  const std::string a = path("shard0.h5");
  const Args base{"campaign", study, "--samples", "16", "--threads", "2", "--quiet", "--out", a};
  Args first = base;
  first.insert(first.end(), {"--shard", "0/2"});
  ASSERT_EQ(run(first).exit_code, 0);
  const std::string bytes = slurp(a);
  Args whole = base;
  whole.push_back("--resume");
  const Outcome o = run(whole);
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("is shard 0/2, not a whole campaign: resume it with --shard 0/2"), std::string::npos)
      << o.all();
  EXPECT_TRUE(slurp(a) == bytes) << "the shard file was modified";
  Args same = whole;
  same.insert(same.end(), {"--shard", "0/2"});
  EXPECT_EQ(run(same).exit_code, 0); // nothing left to do
}

// A layout whose metric has other columns than this version's is refused by resume and report
// (compare still reads it); one that only lacks newer metrics is read (tests/python/
// test_old_files.py), as issue #32 asks.
TEST_F(CampaignTest, AFileOfAnIncompatibleMetricLayoutIsRefusedByResumeAndReportButCompared) {
  const std::string study = paper_study();
  const std::string a = path("new.h5"), old = path("old.h5");
  const Args base{"campaign", study, "--samples", "8", "--threads", "2", "--quiet"};
  Args ra = base, rb = base;
  ra.insert(ra.end(), {"--out", a});
  rb.insert(rb.end(), {"--out", old});
  ASSERT_EQ(run(ra).exit_code, 0);
  ASSERT_EQ(run(rb).exit_code, 0);
  {
    // What another version wrote: max_abs_e with two columns.
    H5File f = H5File::open(old, H5File::Access::kReadWrite);
    f.root().write_string_attribute("metrics", "max_abs_e[2],mu_required");
  }
  Args resume = rb;
  resume.push_back("--resume");
  const Outcome o = run(resume);
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("another set of metrics (max_abs_e[2],mu_required)"), std::string::npos) << o.all();
  const Outcome rep = run({"report", old, "--no-search"});
  EXPECT_EQ(rep.exit_code, 2) << rep.all();
  EXPECT_NE(rep.err.find("run the campaign again to report on it"), std::string::npos) << rep.all();
  const Outcome cmp = run({"compare", a, old});
  EXPECT_EQ(cmp.exit_code, 0) << cmp.all(); // same samples, same results: "same"
}

TEST_F(CampaignTest, MergeRefusesShardsOfAnotherSeedOrAnExistingOutput) {
  const std::string study = paper_study();
  const std::string a = path("seed_default.h5"), b = path("seed_99.h5");
  const Outcome ra =
      run({"campaign", study, "--samples", "16", "--threads", "2", "--quiet", "--shard", "0/2", "--out", a});
  ASSERT_EQ(ra.exit_code, 0) << ra.all();
  const Outcome rb = run({"campaign", study, "--samples", "16", "--threads", "2", "--quiet", "--shard", "1/2",
                          "--seed", "99", "--out", b});
  ASSERT_EQ(rb.exit_code, 0) << rb.all();

  const std::string out = path("merged.h5");
  const Outcome m = run({"merge", out, a, b});
  EXPECT_EQ(m.exit_code, 2) << m.all();
  EXPECT_NE(m.err.find("cannot merge"), std::string::npos) << m.all();
  EXPECT_NE(m.err.find("not shards of the same campaign"), std::string::npos) << m.all();
  EXPECT_FALSE(fs::exists(out));

  // An existing output is kept unless --force.
  write_text(out, "precious");
  const Outcome again = run({"merge", out, a});
  EXPECT_EQ(again.exit_code, 2) << again.all();
  EXPECT_NE(again.err.find("exists"), std::string::npos) << again.all();
  EXPECT_EQ(slurp(out), "precious");
  const Outcome forced = run({"merge", out, a, "--force"});
  EXPECT_EQ(forced.exit_code, 1) << forced.all(); // half of the samples
  EXPECT_EQ(done_of(status_of(out)), 8);
}

// ---------------------------------------------------------------------------------------
// 3. Interruptions

TEST_F(CampaignTest, SigkillAtRandomMomentsThenResumeGivesTheUninterruptedFile) {
  const std::string study = paper_study();
  const long n = 96;
  const fs::path ref = reference(study, n);
  ASSERT_EQ(done_of(status_of(ref)), n);

  std::mt19937 gen(20261213u);
  std::uniform_real_distribution<double> delay_s(0.2, 1.5);
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double delay = delay_s(gen);
    SCOPED_TRACE("iteration " + std::to_string(iteration) + ", SIGKILL after " + std::to_string(delay) +
                 " s");
    const std::string out = path("killed" + std::to_string(iteration) + ".h5");
    // One thread (~3 s in all) so that most delays land mid-run; the resume runs on two.
    const Args args{"campaign", study, "--samples", std::to_string(n), "--quiet", "--out", out};
    Args killed = args;
    killed.insert(killed.end(), {"--threads", "1"});
    const Child c = start(killed);
    ASSERT_GT(c.pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(c.pid, SIGKILL);
    const Outcome k = finish(c);
    const bool ran_out = k.term_signal == 0; // finished before the signal: must hold all the same
    if (ran_out) {
      EXPECT_EQ(k.exit_code, 0) << k.all();
    } else {
      EXPECT_EQ(k.term_signal, SIGKILL) << k.all();
    }
    ASSERT_TRUE(fs::exists(out));

    long done = 0;
    {
      ASSERT_NO_THROW(H5File::open(out, H5File::Access::kReadOnly))
          << "the killed run left an unreadable file";
      const CampaignFile f = CampaignFile::open_read(out);
      const std::vector<std::int64_t> status = f.read_all_status();
      done = done_of(status);
      const std::vector<double> steps = f.read_metric(kMetrics[kSteps], 0, n);
      const std::vector<double> e = f.read_metric(kMetrics[kMaxAbsE], 0, n);
      for (long i = 0; i < n; ++i) {
        if (status[static_cast<size_t>(i)] == -1) continue;
        EXPECT_TRUE(std::isfinite(steps[static_cast<size_t>(i)])) << "done sample " << i << " has no steps";
        if (status[static_cast<size_t>(i)] == static_cast<std::int64_t>(SimStatus::kOk)) {
          for (int c = 0; c < 3; ++c)
            EXPECT_TRUE(std::isfinite(e[static_cast<size_t>(3 * i + c)])) << "sample " << i;
        }
      }
      if (ran_out) {
        EXPECT_EQ(done, n);
      }
    }
    expect_rows_of(ref, out);
    RecordProperty("killed_after_" + std::to_string(iteration),
                   std::to_string(delay) + " s with " + std::to_string(done) + " samples done");

    Args resume = args;
    resume.insert(resume.end(), {"--threads", "2", "--resume"});
    const Outcome r = run(resume);
    ASSERT_EQ(r.exit_code, 0) << r.all();
    EXPECT_NE(r.out.find("96 of 96 done (" + std::to_string(n - done) + " computed by this run"),
              std::string::npos)
        << "the resume must compute exactly the " << n - done << " pending samples\n"
        << r.all();
    expect_same_campaign(ref, out);
  }
}

class CampaignSignal : public CampaignTest, public ::testing::WithParamInterface<int> {};

/// paper_study() on the slower integrator of the studies before issue #13 (dopri5, reference
/// right-hand side, at paper_text's 1e-11: ~30 ms a sample), so that a signal 0.6 s after the
/// start finds the 96 samples still running (the default path does them in ~0.1 s).
std::string slow_paper_study() {
  return study_file("paper_b8_dopri5", with_key(with_key(paper_text(), "integrator", "stepper", "\"dopri5\""),
                                                "integrator", "rhs", "\"reference\""));
}

TEST_P(CampaignSignal, StopsWithTheFinishedSamplesKeptAndResumes) {
  const int sig = GetParam();
  const std::string study = slow_paper_study();
  const long n = 96;
  const fs::path ref = reference(study, n);
  const std::string out = path("stopped.h5");
  const Args args{"campaign", study, "--samples", std::to_string(n), "--quiet", "--out", out};
  Args stopped = args;
  stopped.insert(stopped.end(), {"--threads", "1"});
  const Child c = start(stopped);
  ASSERT_GT(c.pid, 0);
  // Once the file exists the handlers are (about to be) installed; 0.6 s later (about a fifth of
  // the run), stop it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(out) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  ::kill(c.pid, sig);
  const Outcome o = finish(c);
  EXPECT_EQ(o.term_signal, 0) << "the signal must be handled, not kill the process\n" << o.all();
  EXPECT_EQ(o.exit_code, 128 + sig) << o.all();
  EXPECT_NE(o.err.find("interrupted by signal " + std::to_string(sig)), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("--resume"), std::string::npos) << o.all();

  const std::vector<std::int64_t> status = status_of(out);
  const long done = done_of(status);
  EXPECT_LT(done, n) << "the run finished before the signal: nothing was tested";
  EXPECT_NE(o.err.find("after " + std::to_string(done) + " of 96 samples"), std::string::npos) << o.all();
  EXPECT_NE(o.out.find(std::to_string(done) + " of 96 done"), std::string::npos) << o.all();
  {
    const H5File f = H5File::open(out);
    EXPECT_EQ(f.root().read_int_attribute("complete"), 0);
  }
  expect_rows_of(ref, out);

  Args resume = args;
  resume.insert(resume.end(), {"--threads", "2", "--resume"});
  const Outcome r = run(resume);
  ASSERT_EQ(r.exit_code, 0) << r.all();
  EXPECT_NE(r.out.find("96 of 96 done (" + std::to_string(n - done) + " computed by this run"),
            std::string::npos)
      << r.all();
  expect_same_campaign(ref, out);
}

INSTANTIATE_TEST_SUITE_P(Signals, CampaignSignal, ::testing::Values(SIGTERM, SIGINT),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(info.param == SIGTERM ? "SIGTERM" : "SIGINT");
                         });

// ---------------------------------------------------------------------------------------
// 4. Refusals

TEST_F(CampaignTest, RefusalsLeaveAnExistingCampaignByteForByte) {
  const std::string study = path("study.toml");
  write_text(study, paper_text());
  const std::string out = path("c.h5");
  const Args base{"campaign", study, "--threads", "2", "--quiet", "--out", out};
  auto with = [&](Args extra) {
    Args a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const Outcome first = run(with({"--samples", "8"}));
  ASSERT_EQ(first.exit_code, 0) << first.all();
  const std::string bytes = slurp(out);

  struct Refusal {
    Args extra;
    const char* says;
  };
  const std::vector<Refusal> refusals = {
      {{"--samples", "8"}, "--resume to complete it or --force to replace it"},
      {{"--samples", "8", "--resume", "--seed", "5"}, "the seed differs"},
      {{"--samples", "16", "--resume"}, "the number of samples differs"},
      {{"--samples", "8", "--resume", "--force"}, "exclude each other"},
      {{"--samples", "8", "--resume", "--shard", "2/2"}, "--shard"},
      {{"--samples", "8", "--resume", "--shard", "0/2"}, "is a whole campaign, not shard 0/2"},
      {{"--samples", "0", "--force"}, "--samples"},
      {{"--samples", "8", "--force", "--no-such-flag"}, "--no-such-flag"},
  };
  for (const Refusal& r : refusals) {
    const Args args = with(r.extra);
    SCOPED_TRACE(quoted(args));
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_NE(o.all().find(r.says), std::string::npos) << o.all();
    EXPECT_TRUE(slurp(out) == bytes) << "the campaign file was modified";
  }

  // A file that is not HDF5 is refused (2, not the output failure 3) and left as it is.
  const std::string junk = path("junk.h5");
  write_text(junk, "not a campaign\n");
  const Outcome not_hdf5 = run({"campaign", study, "--samples", "8", "--quiet", "--out", junk, "--resume"});
  EXPECT_EQ(not_hdf5.exit_code, 2) << not_hdf5.all();
  EXPECT_NE(not_hdf5.all().find("is not a campaign file that can be resumed"), std::string::npos)
      << not_hdf5.all();
  EXPECT_EQ(slurp(junk), "not a campaign\n");

  // Another study text (a comment more) is another campaign.
  write_text(study, paper_text() + "# changed\n");
  const Outcome o = run(with({"--samples", "8", "--resume"}));
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("the study file differs"), std::string::npos) << o.all();
  EXPECT_TRUE(slurp(out) == bytes) << "the campaign file was modified";

  // The same study again: resuming a complete campaign computes nothing and succeeds.
  write_text(study, paper_text());
  const Outcome same = run(with({"--samples", "8", "--resume"}));
  EXPECT_EQ(same.exit_code, 0) << same.all();
  EXPECT_NE(same.out.find("8 of 8 done (0 computed"), std::string::npos) << same.all();
}

struct BadArgs {
  const char* name;
  std::vector<std::string> args;
  const char* says;
};

void PrintTo(const BadArgs& b, std::ostream* os) {
  *os << b.name;
}

class CampaignBadArgs : public CampaignTest, public ::testing::WithParamInterface<BadArgs> {};

TEST_P(CampaignBadArgs, ExitTwoAndTouchNoFile) {
  const std::string fresh = path("fresh.h5"), existing = path("existing.h5");
  write_text(existing, "precious");
  for (const std::string& out : {fresh, existing}) {
    Args args{"campaign", paper_study(), "--quiet", "--out", out};
    args.insert(args.end(), GetParam().args.begin(), GetParam().args.end());
    SCOPED_TRACE(quoted(args));
    const Outcome o = run(args);
    EXPECT_EQ(o.term_signal, 0) << o.all();
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_NE(o.err.find(GetParam().says), std::string::npos) << o.all();
  }
  EXPECT_FALSE(fs::exists(fresh));
  EXPECT_EQ(slurp(existing), "precious");
}

INSTANTIATE_TEST_SUITE_P(
    Flags, CampaignBadArgs,
    ::testing::Values(BadArgs{"shard_index_not_below_count", {"--shard", "2/2"}, "--shard must be k/K"},
                      BadArgs{"shard_not_numbers", {"--shard", "a/b"}, "--shard must be k/K"},
                      BadArgs{"shard_without_count", {"--shard", "1"}, "--shard must be k/K"},
                      BadArgs{"shard_count_zero", {"--shard", "0/0"}, "--shard must be k/K"},
                      BadArgs{"shard_count_beyond_int", {"--shard", "0/4294967296"}, "--shard"},
                      BadArgs{"shard_index_beyond_int", {"--shard", "99999999999/2"}, "--shard"},
                      BadArgs{"zero_samples", {"--samples", "0"}, "--samples"},
                      BadArgs{"negative_samples", {"--samples", "-3"}, "--samples"},
                      BadArgs{"negative_threads", {"--threads", "-1"}, "--threads"},
                      BadArgs{"unknown_flag", {"--no-such-flag"}, "--no-such-flag"},
                      BadArgs{"resume_and_force", {"--resume", "--force"}, "exclude each other"}),
    [](const ::testing::TestParamInfo<BadArgs>& info) { return std::string(info.param.name); });

struct BadStudy {
  const char* name;
  const char* section;
  const char* key;
  const char* value;
  const char* names; ///< what the message must name
};

void PrintTo(const BadStudy& b, std::ostream* os) {
  *os << b.name;
}

class CampaignBadStudy : public CampaignTest, public ::testing::WithParamInterface<BadStudy> {};

TEST_P(CampaignBadStudy, ExitsTwoNamingKeyAndFileAndCreatesNoFile) {
  const BadStudy& p = GetParam();
  const std::string study = path("bad.toml");
  write_text(study, with_key(paper_text(), p.section, p.key, p.value));
  const std::string fresh = path("fresh.h5"), existing = path("existing.h5");
  write_text(existing, "precious");
  for (const std::string& out : {fresh, existing}) {
    for (const char* mode : {"--force", "--resume"}) {
      const Args args{"campaign", study, "--samples", "8", "--quiet", mode, "--out", out};
      SCOPED_TRACE(quoted(args));
      const Outcome o = run(args);
      EXPECT_EQ(o.exit_code, 2) << o.all();
      EXPECT_NE(o.err.find(study), std::string::npos) << o.all();
      EXPECT_NE(o.err.find(p.names), std::string::npos) << o.all();
    }
  }
  EXPECT_FALSE(fs::exists(fresh));
  EXPECT_EQ(slurp(existing), "precious");
}

INSTANTIATE_TEST_SUITE_P(
    Studies, CampaignBadStudy,
    ::testing::Values(BadStudy{"unknown_campaign_key", "campaign", "blocks", "8", "campaign.blocks"},
                      BadStudy{"unknown_design", "campaign", "design", "\"halton\"", "campaign.design"},
                      BadStudy{"zero_block", "campaign", "block", "0", "campaign.block"},
                      BadStudy{"epsilon_without_delta", "campaign", "target_epsilon", "0.01",
                               "campaign.target_delta"},
                      BadStudy{"bound_not_below_one", "uncertainty", "l", "1.0", "uncertainty.l"},
                      BadStudy{"unknown_side", "uncertainty", "side", "\"both\"", "uncertainty.side"}),
    [](const ::testing::TestParamInfo<BadStudy>& info) { return std::string(info.param.name); });

TEST_F(CampaignTest, AnOutputInAMissingDirectoryIsRefusedBeforeAnyWork) {
  const std::string out = path("no/such/dir/c.h5");
  const Outcome o = run({"campaign", paper_study(), "--samples", "8", "--quiet", "--out", out});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find(out), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("does not exist"), std::string::npos) << o.all();
  EXPECT_FALSE(fs::exists(out));
}

// ---------------------------------------------------------------------------------------
// 5. Failing samples

bool all_nan(const std::vector<double>& v, size_t row, int cols) {
  for (int c = 0; c < cols; ++c) {
    if (!std::isnan(v[row * static_cast<size_t>(cols) + static_cast<size_t>(c)])) return false;
  }
  return true;
}
bool all_finite(const std::vector<double>& v, size_t row, int cols) {
  for (int c = 0; c < cols; ++c) {
    if (!std::isfinite(v[row * static_cast<size_t>(cols) + static_cast<size_t>(c)])) return false;
  }
  return true;
}

TEST_F(CampaignTest, FailingSamplesAreRecordedWithTheirReason) {
  const std::string study = study_file("failing", failing_text());
  const long n = 24;
  const std::string out = path("failing.h5");
  const Outcome o =
      run({"campaign", study, "--samples", std::to_string(n), "--threads", "2", "--quiet", "--out", out});
  EXPECT_EQ(o.exit_code, 1) << o.all();

  std::array<long, kNumSimStatus> counts{};
  std::vector<std::int64_t> status;
  std::vector<std::string> messages;
  std::map<Metric, std::vector<double>> m;
  std::vector<double> pert;
  {
    const CampaignFile f = CampaignFile::open_read(out);
    status = f.read_all_status();
    messages = f.read_messages(0, n);
    for (Metric k : {kMaxAbsE, kRmsE, kMaxAbsEDot, kMuRequired, kMinNormalForce, kPeakTau, kTorqueTv,
                     kFailureTime, kSteps, kRhsEvaluations, kAlpha, kWallTime}) {
      m[k] = f.read_metric(kMetrics[k], 0, n);
    }
    pert = f.read_perturbations(0, n);
    EXPECT_EQ(f.identity().samples, n);
    const H5File h = H5File::open(out);
    EXPECT_EQ(h.root().read_int_attribute("complete"), 1);
  }
  const double duration = 0.1;
  for (long i = 0; i < n; ++i) {
    const auto r = static_cast<size_t>(i);
    SCOPED_TRACE("sample " + std::to_string(i) + ", status " + std::to_string(status[r]) + ", message '" +
                 messages[r] + "'");
    ASSERT_GE(status[r], 0) << "every sample must be done";
    ASSERT_LT(status[r], kNumSimStatus);
    ++counts[static_cast<size_t>(status[r])];
    const auto s = static_cast<SimStatus>(status[r]);
    // The box: symmetric, |E_l| <= 0.3.
    for (int c = 10; c < 15; ++c)
      EXPECT_LE(std::abs(pert[r * kNumSampled + static_cast<size_t>(c)]), 0.3);
    EXPECT_TRUE(all_finite(m[kSteps], r, 1));
    EXPECT_TRUE(all_finite(m[kRhsEvaluations], r, 1));
    EXPECT_GE(m[kSteps][r], 0.0);
    EXPECT_TRUE(all_finite(m[kAlpha], r, 3));
    EXPECT_TRUE(all_finite(m[kWallTime], r, 1));
    if (s == SimStatus::kOk) {
      EXPECT_TRUE(messages[r].empty());
      EXPECT_GT(m[kSteps][r], 0.0);
      EXPECT_TRUE(all_finite(m[kMaxAbsE], r, 3)) << "an ok sample has a NaN max_abs_e";
      EXPECT_TRUE(all_finite(m[kRmsE], r, 3));
      EXPECT_TRUE(all_finite(m[kMaxAbsEDot], r, 3));
      EXPECT_TRUE(all_finite(m[kMuRequired], r, 1));
      EXPECT_TRUE(all_finite(m[kMinNormalForce], r, 2));
      EXPECT_TRUE(all_finite(m[kPeakTau], r, 6));
      EXPECT_TRUE(all_finite(m[kTorqueTv], r, 6));
      EXPECT_TRUE(all_nan(m[kFailureTime], r, 1));
    } else if (is_contact_failure(s)) { // the rows up to the failure: values so far, and when
      EXPECT_FALSE(messages[r].empty());
      EXPECT_TRUE(all_finite(m[kMaxAbsE], r, 3));
      EXPECT_TRUE(all_finite(m[kPeakTau], r, 6));
      ASSERT_TRUE(all_finite(m[kFailureTime], r, 1));
      EXPECT_LE(m[kFailureTime][r], duration);
    } else {
      EXPECT_FALSE(messages[r].empty()) << "a failed sample needs its reason";
      EXPECT_TRUE(all_nan(m[kMaxAbsE], r, 3));
      EXPECT_TRUE(all_nan(m[kRmsE], r, 3));
      EXPECT_TRUE(all_nan(m[kMaxAbsEDot], r, 3));
      EXPECT_TRUE(all_nan(m[kMuRequired], r, 1));
      EXPECT_TRUE(all_nan(m[kPeakTau], r, 6));
      ASSERT_TRUE(all_finite(m[kFailureTime], r, 1));
      EXPECT_GE(m[kFailureTime][r], 0.0);
      EXPECT_LE(m[kFailureTime][r], duration);
    }
  }
  const long ok = counts[static_cast<size_t>(SimStatus::kOk)];
  const long failed = n - ok;
  const long hard = failed - counts[static_cast<size_t>(SimStatus::kContactLost)] -
                    counts[static_cast<size_t>(SimStatus::kSlip)];
  ASSERT_GT(ok, 0) << "the study must keep some samples ok";
  ASSERT_GT(hard, 0) << "the study must make some samples fail";
  EXPECT_GT(counts[static_cast<size_t>(SimStatus::kUnreachable)] +
                counts[static_cast<size_t>(SimStatus::kSingular)],
            0);

  // The counts on stdout and stderr are the file's.
  std::string line = "status         ";
  for (int c = 0; c < kNumSimStatus; ++c) {
    line += std::string(" ") + to_string(static_cast<SimStatus>(c)) + " " +
            std::to_string(counts[static_cast<size_t>(c)]);
  }
  EXPECT_NE(o.out.find(line), std::string::npos) << "expected '" << line << "'\n" << o.all();
  EXPECT_NE(o.out.find("24 of 24 done"), std::string::npos) << o.all();
  EXPECT_NE(o.err.find(std::to_string(failed) + " of 24 samples failed"), std::string::npos) << o.all();

  // Failures are as reproducible as successes (messages included).
  const std::string one = path("failing_threads1.h5");
  const Outcome o1 =
      run({"campaign", study, "--samples", std::to_string(n), "--threads", "1", "--quiet", "--out", one});
  EXPECT_EQ(o1.exit_code, 1) << o1.all();
  expect_same_campaign(out, one);

  // A failed sample replays to the same status and message.
  for (long i = 0; i < n; ++i) {
    const auto r = static_cast<size_t>(i);
    if (status[r] == 0 || is_contact_failure(static_cast<SimStatus>(status[r]))) continue;
    const std::string sim = path("failed_sample.h5");
    const Outcome s =
        run({"simulate", study, "--sample", std::to_string(i), "--samples", std::to_string(n), "--out", sim});
    EXPECT_EQ(s.exit_code, 1) << s.all();
    const H5File f = H5File::open(sim);
    EXPECT_EQ(f.root().read_string_attribute("status"), to_string(static_cast<SimStatus>(status[r])));
    EXPECT_EQ(f.root().read_string_attribute("message"), messages[r]);
    break;
  }
}

// ---------------------------------------------------------------------------------------
// 6. Replay

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

TEST_F(CampaignTest, TheFileStreamedBlockByBlockIsTheFileReadWhole) {
  // A campaign with every kind of row (ok, failed with a message, contact lost) read whole and
  // read as a header plus blocks of 5 rows (the last one short): the same rows, statuses,
  // messages, samples, metrics (bit for bit) and complete samples, and the same counts.
  const long n = 24;
  const std::string out = path("blocks.h5");
  const Outcome o = run({"campaign", study_file("failing", failing_text()), "--samples", std::to_string(n),
                         "--quiet", "--no-search", "--out", out});
  ASSERT_EQ(o.exit_code, 1) << o.all();
  const CampaignData whole = load_campaign(out), header = load_campaign_header(out);
  EXPECT_EQ(header.rows(), 0);
  EXPECT_EQ(header.n, n);
  EXPECT_EQ(header.counts.done, whole.counts.done);
  EXPECT_EQ(header.counts.counts, whole.counts.counts);
  ASSERT_GT(whole.counts.failed(), 0) << "no failed sample: the messages were not tested";
  long next = 0, blocks = 0;
  std::vector<long> ok_rows, failed_rows;
  for_each_sample_block(
      header,
      [&](const CampaignData& b) {
        ++blocks;
        ASSERT_EQ(b.first, next);
        ASSERT_EQ(b.rows(), std::min(5L, n - next));
        for (long k = 0; k < b.rows(); ++k) {
          const long i = b.first + k;
          EXPECT_EQ(b.status[static_cast<size_t>(k)], whole.status[static_cast<size_t>(i)]);
          EXPECT_EQ(b.messages[static_cast<size_t>(k)], whole.messages[static_cast<size_t>(i)]);
          EXPECT_EQ(b.sample(k), whole.sample(i));
          const SampleMetrics mb = b.sample_metrics(k), mw = whole.sample_metrics(i);
          EXPECT_EQ(std::memcmp(mb.values.data(), mw.values.data(), sizeof(double) * mw.values.size()), 0)
              << "sample " << i;
        }
        for (long k : b.ok_rows)
          ok_rows.push_back(b.first + k);
        for (long k : b.failed_rows)
          failed_rows.push_back(b.first + k);
        next += b.rows();
      },
      5);
  EXPECT_EQ(next, n);
  EXPECT_EQ(blocks, 5);
  EXPECT_EQ(ok_rows, whole.ok_rows);
  EXPECT_EQ(failed_rows, whole.failed_rows);
  // A whole file is visited as itself, in one block.
  blocks = 0;
  for_each_sample_block(
      whole, [&](const CampaignData& b) { blocks += &b == &whole; }, 5);
  EXPECT_EQ(blocks, 1);
}

TEST_F(CampaignTest, SimulateSampleReplaysTheCampaignSampleBitForBit) {
  // LHS depends on N and the seed: both are passed to the replay.  Initial errors are sampled too.
  std::string text = paper_text();
  text = with_key(text, "uncertainty", "p_error", "[0.002, 0.002, 0.005]");
  text = with_key(text, "uncertainty", "p_dot_error", "[0.01, 0.01, 0.02]");
  const std::string study = study_file("replay", text);
  const long n = 16;
  const fs::path campaign = reference(study, n, {"--seed", "7"});

  std::vector<std::int64_t> status;
  std::vector<double> emax, pert, steps;
  {
    const CampaignFile f = CampaignFile::open_read(campaign.string());
    status = f.read_all_status();
    emax = f.read_metric(kMetrics[kMaxAbsE], 0, n);
    steps = f.read_metric(kMetrics[kSteps], 0, n);
    pert = f.read_perturbations(0, n);
  }
  std::vector<long> ok;
  for (long i = 0; i < n; ++i) {
    if (status[static_cast<size_t>(i)] == 0) ok.push_back(i);
  }
  ASSERT_GE(ok.size(), 2u);
  for (long i : {ok.front(), ok.back()}) {
    SCOPED_TRACE("sample " + std::to_string(i));
    const auto r = static_cast<size_t>(i);
    const std::string sim = path("sample" + std::to_string(i) + ".h5");
    const Outcome o = run({"simulate", study, "--sample", std::to_string(i), "--samples", std::to_string(n),
                           "--seed", "7", "--out", sim});
    ASSERT_EQ(o.exit_code, 0) << o.all();
    const H5File f = H5File::open(sim);
    const H5Group root = f.root();
    const H5Array<double> e = root.read_doubles("trajectory/e");
    ASSERT_EQ(e.cols(), 3u);
    ASSERT_GT(e.rows(), 0u);
    for (size_t c = 0; c < 3; ++c) {
      double mx = 0.0;
      for (size_t k = 0; k < e.rows(); ++k)
        mx = std::max(mx, std::abs(e(k, c)));
      EXPECT_EQ(bits(mx), bits(emax[3 * r + c]))
          << "max |e| of column " << c << ": simulate " << mx << ", campaign " << emax[3 * r + c];
    }
    const char* groups[] = {"m", "I", "l", "d"};
    for (int g = 0; g < 4; ++g) {
      const H5Array<double> rel = root.read_doubles(std::string("params/relative_error/") + groups[g]);
      ASSERT_EQ(rel.values.size(), 5u);
      for (size_t j = 0; j < 5; ++j) {
        EXPECT_EQ(bits(rel.values[j]), bits(pert[r * kNumSampled + 5 * static_cast<size_t>(g) + j]))
            << groups[g] << (j + 1);
      }
    }
    const H5Array<double> p0 = root.read_doubles("initial/p_error"),
                          v0 = root.read_doubles("initial/p_dot_error");
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(bits(p0.values[j]), bits(pert[r * kNumSampled + kNumSampledParams + j])) << "p_error " << j;
      EXPECT_EQ(bits(v0.values[j]), bits(pert[r * kNumSampled + kNumSampledParams + 3 + j]))
          << "p_dot_error " << j;
    }
    EXPECT_NE(p0.values[0], 0.0) << "the initial error is sampled";
    EXPECT_EQ(static_cast<double>(root.read_int_attribute("steps")), steps[r]);
  }
}

// ---------------------------------------------------------------------------------------
// 7. Progress

TEST_F(CampaignTest, ProgressGoesToStderrAsPlainLinesUnlessQuiet) {
  const std::string study = paper_study();
  const Outcome quiet =
      run({"campaign", study, "--samples", "8", "--threads", "2", "--quiet", "--out", path("q.h5")});
  EXPECT_EQ(quiet.exit_code, 0) << quiet.all();
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find("8 of 8 done"), std::string::npos) << quiet.all();

  const Outcome loud = run({"campaign", study, "--samples", "8", "--threads", "2", "--out", path("l.h5")});
  EXPECT_EQ(loud.exit_code, 0) << loud.all();
  EXPECT_NE(loud.err.find("progress: 8/8 samples (100.0%)"), std::string::npos) << loud.all();
  EXPECT_EQ(loud.err.find('\r'), std::string::npos) << "no terminal redraws in a log";
  EXPECT_EQ(loud.err.find('\033'), std::string::npos) << "no escape sequences in a log";
  std::istringstream lines(loud.err);
  for (std::string line; std::getline(lines, line);)
    EXPECT_EQ(line.rfind("progress: ", 0), 0u) << line;
  EXPECT_EQ(loud.out.find("progress"), std::string::npos) << "progress belongs on stderr";
}

} // namespace
} // namespace bipedmc

namespace bipedmc {
namespace {

TEST_F(CampaignTest, ReportComparesTheRequiredFrictionWithTheComBound) {
  // A box of 1e-9 relative errors: the controller's model is the plant's to rounding, so the
  // friction-optimal split needs exactly the CoM bound, and the paper's pseudo-inverse does not.
  std::string text = paper_text();
  for (const char* group : {"m", "I", "l", "d"})
    text = with_key(text, "uncertainty", group, "1e-9");
  text = with_key(text, "campaign", "samples", "4");
  const auto excess = [&](const std::string& distribution) {
    const std::string name = "exact_" + distribution;
    const std::string study =
        study_file(name, with_key(text, "controller", "distribution", "\"" + distribution + "\""));
    const std::string out = path(name + ".h5");
    const Outcome c = run({"campaign", study, "--quiet", "--out", out});
    EXPECT_EQ(c.exit_code, 0) << c.all();
    const Outcome r = run({"report", out, "--no-search"});
    EXPECT_EQ(r.exit_code, 0) << r.all();
    EXPECT_NE(r.out.find("## Friction"), std::string::npos) << r.all();
    const nlohmann::json j = nlohmann::json::parse(slurp(path(name + ".report.json")));
    EXPECT_EQ(j["friction"]["distribution"], distribution);
    EXPECT_EQ(j["friction"]["n"], 4);
    return j["friction"]["excess_over_bound_worst"].get<double>();
  };
  EXPECT_LT(std::abs(excess("friction_optimal")), 1e-6);
  EXPECT_GT(excess("pseudo_inverse"), 0.5); // the paper's split needs more than twice the bound
}

TEST_F(CampaignTest, ReportOfACampaignWithoutCompleteTrajectoryStatesThatNothingIsEstimated) {
  const std::string study = study_file(
      "all_fail", "[uncertainty]\nmode = \"plant_variation\"\nl = 0.6\n[campaign]\nsamples = 6\nblock = 3\n");
  const std::string out = path("all_fail.h5");
  const Outcome c = run({"campaign", study, "--quiet", "--out", out});
  ASSERT_EQ(c.exit_code, 1) << c.all();
  const Outcome r = run({"report", out, "--no-search"});
  ASSERT_EQ(r.exit_code, 0) << r.all();
  // Every sample failed in closed loop (the plant cannot reach, or straightens a knee): nothing
  // ended ok, and each failure counts as a friction exceedance (censored, src/campaign/README.md).
  EXPECT_NE(r.out.find("0 ended ok, 6 failed in closed loop"), std::string::npos) << r.all();
  EXPECT_NE(r.out.find("Fraction needing mu > 0.4: 1 (6/6"), std::string::npos) << r.all();
  EXPECT_NE(r.out.find("worst realized nu: n/a (no sample ended ok)"), std::string::npos) << r.all();
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.all();
  EXPECT_TRUE(fs::exists(path("all_fail.report.json")));
  EXPECT_TRUE(fs::exists(path("all_fail.report.md")));
}

} // namespace
} // namespace bipedmc
