// Fault injection (issue #11): SIGKILL, SIGTERM and SIGINT at random moments of `campaign`,
// `tune`, `design` and an `mpirun -n 2` campaign (when MPI is built); each run is then resumed
// (its file exists and is incomplete) or rerun (no file: killed before it was published) and
// must give the uninterrupted result bit for bit -- every dataset, and every root attribute but
// the wall time.  A handled signal (SIGTERM, SIGINT) must end the run with 128 + signal, or
// with 0 when it came after the end; a killed run (SIGKILL, or a signal that arrived before
// the handlers were installed) may leave only its own temporary file.
//
// The moments are fractions of the measured uninterrupted run (0 to 1.1: from the process's
// start, through the file's creation, to after the end), drawn from a seed printed at the
// start (BIPEDMC_FAULT_SEED overrides it), so a failing moment can be replayed.
#include <cstdlib>
#include <iostream>

#include "campaign_test_util.hpp"

namespace bipedmc {
namespace {

std::uint32_t fault_seed() {
  static const std::uint32_t seed = [] {
    const char* env = std::getenv("BIPEDMC_FAULT_SEED");
    const std::uint32_t s =
        env != nullptr ? static_cast<std::uint32_t>(std::strtoul(env, nullptr, 10)) : 20261215u;
    std::cout << "fault injection seed " << s << " (BIPEDMC_FAULT_SEED)\n";
    return s;
  }();
  return seed;
}

const char* signal_name(int sig) {
  return sig == SIGKILL ? "SIGKILL" : sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "?";
}

/// Every root attribute of the two files equal, `except` excepted.
void expect_same_root_attributes(const fs::path& a, const fs::path& b,
                                 const std::vector<std::string>& except) {
  const H5File fa = H5File::open(a.string()), fb = H5File::open(b.string());
  const H5Group ra = fa.root(), rb = fb.root();
  std::vector<std::string> na = ra.attribute_names(), nb = rb.attribute_names();
  ASSERT_EQ(na, nb);
  for (const std::string& name : na) {
    if (std::find(except.begin(), except.end(), name) != except.end()) continue;
    const H5Id attr_a(H5Aopen(ra.id(), name.c_str(), H5P_DEFAULT), H5Aclose);
    const H5Id type(H5Aget_type(attr_a.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_STRING) {
      EXPECT_EQ(ra.read_string_attribute(name), rb.read_string_attribute(name)) << "attribute " << name;
    } else if (cls == H5T_INTEGER) {
      EXPECT_EQ(ra.read_ints_attribute(name), rb.read_ints_attribute(name)) << "attribute " << name;
    } else {
      const std::vector<double> va = ra.read_doubles_attribute(name), vb = rb.read_doubles_attribute(name);
      ASSERT_EQ(va.size(), vb.size()) << name;
      EXPECT_EQ(0, std::memcmp(va.data(), vb.data(), va.size() * sizeof(double))) << "attribute " << name;
    }
  }
}

/// Every dataset of the two files equal bit for bit (a dataset named "*wall_time": its shape).
void expect_same_datasets(const fs::path& a, const fs::path& b) {
  const auto da = read_datasets(a), db = read_datasets(b);
  ASSERT_EQ(da.size(), db.size());
  ASSERT_GT(da.size(), 5u);
  for (const auto& [name, x] : da) {
    ASSERT_TRUE(db.count(name)) << name;
    const RawDataset& y = db.at(name);
    ASSERT_EQ(x.dims, y.dims) << name;
    if (name.find("wall_time") != std::string::npos) continue;
    EXPECT_TRUE(x.bytes == y.bytes) << "/" << name << " differs";
  }
}

class FaultInjection : public CampaignTest {
protected:
  /// Starts `args` (through `launcher` when given), strikes with `sig` after `delay` seconds
  /// and returns the outcome; SIGKILL of a launched job kills every rank.
  Outcome strike(const Args& args, int sig, double delay, const Args& launcher = {}) {
    const Child c = bipedmc::start(args, dir_ / ("strike" + std::to_string(++runs_)), launcher);
    EXPECT_GT(c.pid, 0);
    if (c.pid <= 0) return {};
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    if (!launcher.empty() && sig == SIGKILL) {
      kill_group(c);
      Outcome o;
      o.term_signal = SIGKILL;
      return o;
    }
    ::kill(c.pid, sig);
    if (!launcher.empty()) {
      // mpirun forwards the signal to the ranks; whatever it does, nothing may outlive it.
      const Outcome o = finish(c);
      kill_group(c);
      return o;
    }
    return finish(c);
  }

  /// What every strike must leave: a handled signal exits 128 + sig (0: it came after the
  /// end) and leaves no temporary file; a killed run leaves at most its own.
  void expect_clean_stop(const Outcome& o, int sig, const std::string& out, bool launched = false) {
    if (o.term_signal != 0) {
      EXPECT_EQ(o.term_signal, sig) << o.all();
      if (sig != SIGKILL) {
        // The default action: only before the handlers exist, i.e. before any file.
        EXPECT_FALSE(fs::exists(out)) << "killed by " << signal_name(sig) << " with the file already there\n"
                                      << o.all();
        EXPECT_TRUE(test::temporaries_beside(out).empty());
      }
      return;
    }
    if (launched) return; // mpirun's own exit status on a forwarded signal (issue #11: the lead's)
    EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 128 + sig) << o.all();
    EXPECT_TRUE(test::temporaries_beside(out).empty()) << o.all();
  }

  /// A fraction of the uninterrupted run's duration in [0, 1.1).
  double moment(std::mt19937& gen, double duration) {
    return std::uniform_real_distribution<double>(0.0, 1.1)(gen) * duration;
  }

  static double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

TEST_F(FaultInjection, CampaignResumesToTheUninterruptedFileAfterAnySignalAtAnyMoment) {
  const std::string study = study_file("paper_b8", paper_text());
  const long n = 32;
  const Args args{"campaign", study, "--samples", std::to_string(n), "--threads", "1", "--quiet"};
  const std::string ref = path("ref.h5");
  Args ref_args = args;
  ref_args.insert(ref_args.end(), {"--out", ref});
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome w = run(ref_args);
  const double duration = seconds_since(t0);
  ASSERT_EQ(w.exit_code, 0) << w.all();
  std::mt19937 gen(fault_seed());
  for (int sig : {SIGKILL, SIGTERM, SIGINT}) {
    const double delay = moment(gen, duration);
    std::cout << ::testing::UnitTest::GetInstance()->current_test_info()->name() << ": " << signal_name(sig)
              << " after " << delay << " s of an uninterrupted " << duration << " s" << std::endl;
    SCOPED_TRACE(std::string(signal_name(sig)) + " after " + std::to_string(delay) + " s of " +
                 std::to_string(duration) + " s");
    const std::string out = path(std::string("c_") + signal_name(sig) + ".h5");
    Args first = args;
    first.insert(first.end(), {"--out", out});
    const Outcome o = strike(first, sig, delay);
    expect_clean_stop(o, sig, out);
    Args again = first;
    again.push_back(fs::exists(out) ? "--resume" : "--force");
    const Outcome r = run(again);
    ASSERT_EQ(r.exit_code, 0) << r.all();
    expect_same_campaign(ref, out);
    RecordProperty(std::string("campaign_") + signal_name(sig), std::to_string(delay) + " s");
  }
}

TEST_F(FaultInjection, MpiCampaignResumesToTheUninterruptedFileAfterAnySignalAtAnyMoment) {
#ifndef BIPEDMC_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#else
  const Args mpirun{BIPEDMC_MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-n", "2"};
  const std::string study = study_file("paper_b8", paper_text());
  const long n = 32;
  const fs::path ref = reference(study, n); // 2 threads, one process: the same file
  const Args args{"campaign", study, "--samples", std::to_string(n), "--threads", "1", "--quiet"};
  // The uninterrupted 2-rank run: its duration, and (test_mpi.cpp) the single-process file.
  const std::string whole = path("whole.h5");
  Args whole_args = args;
  whole_args.insert(whole_args.end(), {"--out", whole});
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome w = finish(bipedmc::start(whole_args, dir_ / "whole", mpirun));
  const double duration = seconds_since(t0);
  ASSERT_EQ(w.exit_code, 0) << w.all();
  std::mt19937 gen(fault_seed() + 1);
  for (int sig : {SIGKILL, SIGTERM, SIGINT}) {
    const double delay = moment(gen, duration);
    std::cout << ::testing::UnitTest::GetInstance()->current_test_info()->name() << ": " << signal_name(sig)
              << " after " << delay << " s of an uninterrupted " << duration << " s" << std::endl;
    SCOPED_TRACE(std::string("mpirun -n 2, ") + signal_name(sig) + " after " + std::to_string(delay) +
                 " s of " + std::to_string(duration) + " s");
    const std::string out = path(std::string("mpi_") + signal_name(sig) + ".h5");
    Args first = args;
    first.insert(first.end(), {"--out", out});
    const Outcome o = strike(first, sig, delay, mpirun);
    expect_clean_stop(o, sig, out, true);
    Args again = first;
    again.push_back(fs::exists(out) ? "--resume" : "--force");
    const Outcome r = run(again); // resumed by one process: the same file
    ASSERT_EQ(r.exit_code, 0) << r.all();
    expect_same_campaign(ref, out);
    RecordProperty(std::string("mpi_") + signal_name(sig), std::to_string(delay) + " s");
  }
#endif
}

std::string small_tune_study() {
  const std::string text = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper_tune.toml");
  return with_key(with_key(text, "integrator", "abs_tol", "1e-10"), "integrator", "rel_tol", "1e-10");
}

TEST_F(FaultInjection, TuneResumesToTheUninterruptedSweepAfterAnySignalAtAnyMoment) {
  const std::string study = study_file("tune_small", small_tune_study());
  const Args args{"tune", study, "--gain-sets", "4", "--samples", "6", "--threads", "1", "--quiet"};
  const std::string ref = path("ref.h5");
  Args ref_args = args;
  ref_args.insert(ref_args.end(), {"--out", ref});
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome w = run(ref_args);
  const double duration = seconds_since(t0);
  ASSERT_EQ(w.exit_code, 0) << w.all();
  std::mt19937 gen(fault_seed() + 2);
  for (int sig : {SIGKILL, SIGTERM, SIGINT}) {
    const double delay = moment(gen, duration);
    std::cout << ::testing::UnitTest::GetInstance()->current_test_info()->name() << ": " << signal_name(sig)
              << " after " << delay << " s of an uninterrupted " << duration << " s" << std::endl;
    SCOPED_TRACE(std::string(signal_name(sig)) + " after " + std::to_string(delay) + " s of " +
                 std::to_string(duration) + " s");
    const std::string out = path(std::string("t_") + signal_name(sig) + ".h5");
    Args first = args;
    first.insert(first.end(), {"--out", out});
    const Outcome o = strike(first, sig, delay);
    expect_clean_stop(o, sig, out);
    bool complete = false;
    if (fs::exists(out)) {
      const H5File f = H5File::open(out);
      complete = f.root().read_int_attribute("complete") == 1;
    }
    if (!complete) {
      Args again = first;
      again.push_back(fs::exists(out) ? "--resume" : "--force");
      const Outcome r = run(again);
      ASSERT_EQ(r.exit_code, 0) << r.all();
    }
    expect_same_datasets(ref, out);
    expect_same_root_attributes(ref, out, {"wall_time"});
    RecordProperty(std::string("tune_") + signal_name(sig), std::to_string(delay) + " s");
  }
}

TEST_F(FaultInjection, DesignRerunWritesTheUninterruptedStudyAfterAnySignalAtAnyMoment) {
  // The paper's study with a reduced design (an eighth of the box samples, 21 reference points,
  // a twentieth of the search): ~0.7 s instead of ~11 s.
  std::string text = slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml");
  text = with_key(text, "design", "samples", "128");
  text = with_key(text, "design", "worst_case_evaluations", "100");
  text = with_key(text, "design", "reference_points", "21");
  const std::string study = study_file("paper_design_small", text);
  const std::string out = path("designed.toml");
  const Args args{"design", study, "--output", out, "--threads", "2"};
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome w = run(args);
  const double duration = seconds_since(t0);
  ASSERT_EQ(w.exit_code, 0) << w.all();
  const std::string expected = slurp(out);
  ASSERT_FALSE(expected.empty());
  std::mt19937 gen(fault_seed() + 3);
  for (int sig : {SIGKILL, SIGTERM, SIGINT}) {
    const double delay = moment(gen, duration);
    std::cout << ::testing::UnitTest::GetInstance()->current_test_info()->name() << ": " << signal_name(sig)
              << " after " << delay << " s of an uninterrupted " << duration << " s" << std::endl;
    SCOPED_TRACE(std::string(signal_name(sig)) + " after " + std::to_string(delay) + " s of " +
                 std::to_string(duration) + " s");
    fs::remove(out);
    for (const std::string& t :
         test::temporaries_beside(out)) // a SIGKILL may leave one: nothing can remove it
      fs::remove(fs::path(out).parent_path() / t);
    const Outcome o = strike(args, sig, delay);
    if (o.term_signal == 0) {
      EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 128 + sig) << o.all();
    } else {
      EXPECT_EQ(o.term_signal, sig) << o.all();
    }
    if (sig != SIGKILL) {
      EXPECT_TRUE(test::temporaries_beside(out).empty()) << o.all();
    }
    // All or nothing: never a partial study under the output's name.
    if (fs::exists(out)) {
      EXPECT_EQ(slurp(out), expected);
    }
    // The rerun replaces what the struck run may have published in full (--force).
    Args rerun = args;
    rerun.push_back("--force");
    const Outcome r = run(rerun);
    ASSERT_EQ(r.exit_code, 0) << r.all();
    EXPECT_EQ(slurp(out), expected);
    RecordProperty(std::string("design_") + signal_name(sig), std::to_string(delay) + " s");
  }
}

// A campaign whose samples are slow (rk4 at dt_fixed = 1e-8 s: 10^7 steps, about a minute a
// sample) answers SIGINT within one integration step, not at the end of the samples in flight:
// the stop request is polled at every accepted step (ode::StepperSettings::cancel).
TEST_F(FaultInjection, SigintIsAnsweredWithinTwoSecondsOnASlowStudy) {
  std::string text = with_key(paper_text(), "integrator", "stepper", "\"rk4\"");
  text = with_key(text, "integrator", "dt_fixed", "1e-8");
  const std::string study = study_file("slow_rk4", text);
  const std::string out = path("slow.h5");
  const Child c = start({"campaign", study, "--samples", "16", "--threads", "1", "--quiet", "--out", out});
  ASSERT_GT(c.pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(out) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(500)); // inside the first sample
  const auto t_signal = std::chrono::steady_clock::now();
  ::kill(c.pid, SIGINT);
  // Not finish(): a run that ignores the signal must not hold the test for minutes.
  int status = 0;
  pid_t done = 0;
  while ((done = ::waitpid(c.pid, &status, WNOHANG)) == 0 && seconds_since(t_signal) < 10.0)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double answered = seconds_since(t_signal);
  if (done == 0) {
    ::kill(c.pid, SIGKILL);
    ::waitpid(c.pid, &status, 0);
  }
  EXPECT_LT(answered, 2.0) << "SIGINT answered after " << answered << " s";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 128 + SIGINT);
  EXPECT_TRUE(test::temporaries_beside(out).empty());
}

} // namespace
} // namespace bipedmc
