// Faults of the output medium and of the memory (issue #11): a full disk, a campaign that cannot
// fit, a stop signal while a large campaign file is being allocated, an allocation that cannot
// be served.  Each must end in one line on stderr and the documented exit status, never a crash
// (before the fix, a full disk ended in a segfault inside HDF5's shutdown at exit), with no
// temporary file left and any existing output untouched.
//
// The small disks are tmpfs mounts made by the test: it needs root (CAP_SYS_ADMIN); otherwise
// those tests skip and say why.  The allocation test limits the address space of a child
// (setrlimit RLIMIT_AS), which needs no privilege.
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "campaign/campaign_size.hpp"
#include "campaign_test_util.hpp"
#include "exec/atomic_file.hpp"

namespace bipedmc {
namespace {

/// Lines of a text (a last line without '\n' counts).
int line_count(const std::string& text) {
  int n = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  if (!text.empty() && text.back() != '\n') ++n;
  return n;
}

std::string nominal_text() {
  return slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "nominal.toml");
}

/// A directory with a tmpfs of `size` ("2m") mounted on it for the test's lifetime.
class SmallDisk {
public:
  SmallDisk(const fs::path& dir, const std::string& size) : dir_(dir) {
    fs::create_directories(dir_);
    if (::geteuid() != 0) {
      why_ = "needs root to mount a tmpfs (running as uid " + std::to_string(::geteuid()) + ")";
      return;
    }
    const std::string options = "size=" + size;
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, options.c_str()) != 0) {
      why_ = std::string("cannot mount a tmpfs: ") + std::strerror(errno);
      return;
    }
    mounted_ = true;
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  bool mounted() const { return mounted_; }
  const std::string& why_not() const { return why_; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// Fills the disk with a file of `bytes` bytes (to leave a given amount free).
  void fill(const std::string& name, std::size_t bytes) const {
    std::ofstream out(path(name), std::ios::binary);
    const std::string block(1 << 16, 'x');
    for (std::size_t done = 0; done < bytes; done += block.size())
      out.write(block.data(), static_cast<std::streamsize>(std::min(block.size(), bytes - done)));
  }

private:
  fs::path dir_;
  bool mounted_ = false;
  std::string why_;
};

#define REQUIRE_MOUNTED(disk)                                                                                \
  if (!(disk).mounted()) GTEST_SKIP() << (disk).why_not()

class DiskFull : public CampaignTest {};

TEST_F(DiskFull, SimulateExitsThreeWithOneLineAndKeepsTheExistingFile) {
  SmallDisk disk(dir_ / "disk", "2m");
  REQUIRE_MOUNTED(disk);
  // 10 001 output rows of ~70 columns: ~5.6 MB, more than the disk.
  const std::string study =
      study_file("nominal_dense", with_key(nominal_text(), "integrator", "dt_output", "1e-5"));
  const std::string out = disk.path("sim.h5");
  write_text(out, "the previous result");
  const Outcome o = run({"simulate", study, "--out", out});
  EXPECT_EQ(o.term_signal, 0) << "crashed\n" << o.all();
  EXPECT_EQ(o.exit_code, 3) << o.all();
  EXPECT_EQ(line_count(o.err), 1) << o.all();
  EXPECT_NE(o.err.find("cannot write " + out), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("No space left on device"), std::string::npos) << o.all();
  EXPECT_EQ(slurp(out), "the previous result");
  EXPECT_TRUE(test::temporaries_beside(out).empty());
}

TEST_F(DiskFull, ACampaignThatCannotFitIsRefusedBeforeAnyFileWithItsSizeAndTheFreeSpace) {
  SmallDisk disk(dir_ / "disk", "2m");
  REQUIRE_MOUNTED(disk);
  const std::string study = study_file("nominal", nominal_text());
  const std::string out = disk.path("c.h5");
  for (const char* samples : {"1099511627776", "20000"}) {
    SCOPED_TRACE(std::string("--samples ") + samples);
    const Outcome o = run({"campaign", study, "--samples", samples, "--quiet", "--out", out});
    EXPECT_EQ(o.term_signal, 0) << o.all();
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_EQ(line_count(o.err), 1) << o.all();
    const std::uint64_t need = estimate_campaign_bytes(std::stol(samples));
    EXPECT_NE(o.err.find("needs about " + format_bytes(need)), std::string::npos) << o.all();
    EXPECT_NE(o.err.find(" free"), std::string::npos) << o.all();
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(test::temporaries_beside(out).empty());
  }
}

TEST(CampaignSize, TheEstimateBoundsTheFileFromAboveAndGrowsByOneRowPerSample) {
  // One row of every per-sample dataset: 26 perturbation/initial values, status, message, metrics,
  // and one value per varied implementation factor.
  std::uint64_t row = kNumSampled * 8 + 8 + kMessageWidth;
  for (const MetricInfo& m : kMetrics)
    row += 8u * static_cast<std::uint64_t>(m.cols);
  EXPECT_EQ(campaign_bytes_per_sample(), row);
  EXPECT_EQ(campaign_bytes_per_sample(3), row + 24u);
  EXPECT_EQ(estimate_campaign_bytes(1001, 2) - estimate_campaign_bytes(1, 2), 1000 * (row + 16u));
  EXPECT_EQ(estimate_campaign_bytes(1001) - estimate_campaign_bytes(1), 1000 * row);
  EXPECT_EQ(estimate_campaign_bytes(std::numeric_limits<long>::max()),
            std::numeric_limits<std::uint64_t>::max())
      << "saturates, never wraps";
  EXPECT_EQ(format_bytes(999), "999 B");
  EXPECT_EQ(format_bytes(1500000), "1.5 MB");
}

TEST_F(DiskFull, TheEstimateIsAnUpperBoundOfARealFile) {
  // A file of 3000 samples, created and then stopped (SIGTERM) after its first block: the file has
  // its final size from creation on (every dataset allocated).
  const std::string study = study_file("nominal_b8", with_key(nominal_text(), "campaign", "block", "8"));
  const std::string out = path("sized.h5");
  const long n = 3000;
  const Child c = start({"campaign", study, "--samples", std::to_string(n), "--threads", "1", "--quiet",
                         "--no-search", "--out", out});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(out) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(c.pid, SIGTERM);
  const Outcome o = finish(c);
  ASSERT_EQ(o.exit_code, 128 + SIGTERM) << o.all();
  const auto size = static_cast<std::uint64_t>(fs::file_size(out));
  EXPECT_LE(size, estimate_campaign_bytes(n));
  EXPECT_GE(size, estimate_campaign_bytes(n) - 256 * 1024)
      << "the estimate is more than its margin too large";
}

TEST_F(DiskFull, ASearchWhoseCopyDoesNotFitExitsThreeAndKeepsTheCampaign) {
  SmallDisk disk(dir_ / "disk", "2m");
  REQUIRE_MOUNTED(disk);
  // No search start: the phase stores an empty search, through the same copy.
  const std::string study =
      study_file("nominal_no_starts", with_key(nominal_text(), "campaign", "worst_case_starts", "0"));
  const std::string made = path("c.h5");
  const Outcome c = run({"campaign", study, "--samples", "64", "--quiet", "--no-search", "--out", made});
  ASSERT_TRUE(c.exit_code == 0 || c.exit_code == 1) << c.all();
  const std::string out = disk.path("c.h5");
  fs::copy_file(made, out);
  // Leave less free space than the file takes: the search writes into a copy (atomic publish).
  struct statvfs st {};
  ASSERT_EQ(::statvfs(disk.path("").c_str(), &st), 0);
  const auto free = static_cast<std::size_t>(st.f_bavail * st.f_frsize);
  const auto size = static_cast<std::size_t>(fs::file_size(out));
  ASSERT_GT(free, size / 2);
  disk.fill("filler", free - size / 2);
  const std::string before = slurp(out);
  const Outcome o = run({"search", out, "--threads", "1"});
  EXPECT_EQ(o.term_signal, 0) << "crashed\n" << o.all();
  EXPECT_EQ(o.exit_code, 3) << o.all();
  EXPECT_EQ(line_count(o.err), 1) << o.all();
  EXPECT_EQ(slurp(out), before) << "the campaign file changed";
  EXPECT_TRUE(test::temporaries_beside(out).empty());
}

TEST_F(DiskFull, AFailedHdf5CloseDoesNotCrashTheProcessAtExit) {
  SmallDisk disk(dir_ / "disk", "1m");
  REQUIRE_MOUNTED(disk);
  const std::string full = disk.path("big.h5"), other = path("other.h5");
  // In a child: writing 4 MB into a 1 MB disk fails, the file's close fails too (its metadata
  // cannot be flushed); the library must still serve other files, and the process must exit
  // normally (HDF5's own atexit shutdown dereferenced the half-closed file: SIGSEGV).
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int code = 0;
    try {
      // As simulate writes its file: a temporary name, removed on failure.
      write_file_atomically(
          full,
          [&](const std::string& tmp) {
            H5File f = H5File::create(tmp, H5File::Create::kTruncate);
            std::mt19937_64 gen(11);
            std::uniform_real_distribution<double> u(0.0, 1.0);
            std::vector<double> values(512);
            for (double& v : values)
              v = u(gen);
            {
              H5Group root = f.root();
              for (int k = 0; k < 400; ++k) // 400 x 4 kB: more than the disk, in small writes
                root.write_dataset("x" + std::to_string(k), values.data(), values.size());
            }
            f.close();
          },
          true);
      code = 10; // no failure: nothing tested
    } catch (const std::exception&) {
    }
    try {
      {
        H5File g = H5File::create(other, H5File::Create::kTruncate);
        g.root().write_dataset("z", std::vector<double>{1.0, 2.0});
        g.close();
      }
      const H5File g = H5File::open(other);
      if (g.root().read_doubles("z").values != std::vector<double>{1.0, 2.0}) code = 11;
    } catch (const std::exception&) {
      code = 12;
    }
    std::exit(code); // runs the exit handlers: HDF5's shutdown included
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal "
                                 << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "10: the write did not fail; 11, 12: another file could not be written";
}

TEST_F(DiskFull, AStopSignalWhileALargeCampaignFileIsAllocatedRemovesIt) {
  SmallDisk disk(dir_ / "disk", "600m");
  REQUIRE_MOUNTED(disk);
  std::string text = with_key(nominal_text(), "campaign", "design", "\"random\"");
  const std::string study = study_file("nominal_random", text);
  const std::string out = disk.path("c.h5");
  // ~555 MB: allocating and filling it takes seconds; the signal comes as soon as the
  // temporary file exists.
  const long n = 610000;
  ASSERT_LT(estimate_campaign_bytes(n), 600ull << 20);
  for (int sig : {SIGTERM, SIGINT}) {
    SCOPED_TRACE("signal " + std::to_string(sig));
    const auto t0 = std::chrono::steady_clock::now();
    const Child c = start({"campaign", study, "--samples", std::to_string(n), "--quiet", "--out", out});
    const auto deadline = t0 + std::chrono::seconds(30);
    while (test::temporaries_beside(out).empty() && !fs::exists(out) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::kill(c.pid, sig);
    const auto t_signal = std::chrono::steady_clock::now();
    const Outcome o = finish(c);
    const double answered =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_signal).count();
    RecordProperty("answered_s_" + std::to_string(sig), std::to_string(answered));
    EXPECT_EQ(o.term_signal, 0) << o.all();
    EXPECT_EQ(o.exit_code, 128 + sig) << o.all();
    EXPECT_EQ(line_count(o.err), 1) << o.all();
    EXPECT_NE(o.err.find("while creating " + out), std::string::npos) << o.all();
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(test::temporaries_beside(out).empty());
  }
}

/// Runs BIPEDMC_BINARY with `args` in a child whose address space is limited to `bytes`.
Outcome run_limited(const Args& args, rlim_t bytes, const fs::path& log_stem) {
  Outcome o;
  const std::string out_log = log_stem.string() + ".out", err_log = log_stem.string() + ".err";
  const pid_t pid = ::fork();
  if (pid < 0) return o;
  if (pid == 0) {
    const rlimit limit{bytes, bytes};
    ::setrlimit(RLIMIT_AS, &limit);
    const int out = ::open(out_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<std::string> strings{BIPEDMC_BINARY};
    strings.insert(strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : strings)
      argv.push_back(s.data());
    argv.push_back(nullptr);
    ::setenv("OMP_NUM_THREADS", "1", 1); // each OpenMP thread stack counts against the limit
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.term_signal = WTERMSIG(status);
  o.out = slurp(out_log);
  o.err = slurp(err_log);
  return o;
}

TEST_F(DiskFull, AnOutputGridThatCannotBeAllocatedEndsInOneLineNotAnAbort) {
  // dt_output = 1e-8 over 0.1 s: 10^7 + 1 rows.  Refused by the default row bound 10^6 (2);
  // with the bound raised to its largest allowed value (10^7 rows at 2e-8 s: 5·10^6 + 1 rows,
  // about 2.4 GB of series), the allocation fails under a 1.5 GB address space: an output
  // failure (3), one line, never std::terminate (134).
  const std::string refused =
      study_file("dt_refused", with_key(nominal_text(), "integrator", "dt_output", "1e-8"));
  const std::string raised =
      study_file("dt_raised", with_key(with_key(nominal_text(), "integrator", "dt_output", "2e-8"),
                                       "integrator", "max_output_rows", "10000000"));
  const rlim_t limit = rlim_t{1500} << 20;
  for (const auto& [study, expected] : {std::pair{refused, 2}, std::pair{raised, 3}}) {
    SCOPED_TRACE(study);
    const std::string out = path("dt.h5");
    const Outcome o = run_limited({"simulate", study, "--out", out}, limit, dir_ / "limited");
    EXPECT_EQ(o.term_signal, 0) << o.all();
    EXPECT_EQ(o.exit_code, expected) << o.all();
    EXPECT_EQ(line_count(o.err), 1) << o.all();
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(test::temporaries_beside(out).empty());
  }
}

} // namespace
} // namespace bipedmc
