// The one mapping from the exception that ended a command to its exit status
// (src/exec/exit_status.hpp, README.md "Exit statuses"): every typed error, the types that
// predate them, and untyped exceptions — std::invalid_argument is not "bad input" any more;
// then the command line: each kind of error ends a command with its status and one line.
#include <filesystem>
#include <new>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "base/errors.hpp"
#include "campaign/campaign_file.hpp"
#include "cli_test_util.hpp"
#include "control/lyapunov_design.hpp"
#include "design/gain_design.hpp"
#include "exec/exit_status.hpp"
#include "io/study_file.hpp"

namespace bipedmc {
namespace {

template <class E> int status_of(const E& e) {
  return exit_status(std::make_exception_ptr(e));
}

TEST(ExitStatus, NoExceptionIsSuccess) {
  EXPECT_EQ(exit_status(nullptr), kExitOk);
}

TEST(ExitStatus, BadInputAndRefusalsAreTwo) {
  EXPECT_EQ(status_of(UsageError("--resume and --force exclude each other")), kExitBadInput);
  EXPECT_EQ(status_of(InputError("x.h5 is not a campaign file")), kExitBadInput);
  EXPECT_EQ(status_of(RefusalError("no")), kExitBadInput);
  EXPECT_EQ(status_of(OutputExists("out.h5")), kExitBadInput);
  EXPECT_EQ(status_of(StudyError("s.toml", "controller.Lambda", "must be > 0")), kExitBadInput);
  EXPECT_EQ(status_of(CampaignRefused("out.h5 exists")), kExitBadInput);
  EXPECT_EQ(status_of(CampaignMismatch("another campaign")), kExitBadInput);
  EXPECT_EQ(status_of(DesignRefused(DesignRefused::Kind::kNoKMin, "K <= 0")), kExitBadInput);
  EXPECT_EQ(status_of(DesignError(DesignError::Kind::kInfeasible, "nu >= 1")), kExitBadInput);
}

TEST(ExitStatus, OutputFailuresAndUntypedErrorsAreThree) {
  EXPECT_EQ(status_of(OutputError("out.h5", "No space left on device")), kExitIoError);
  // Deep code's std::invalid_argument is a bug or an unclassified failure, not the user's input.
  EXPECT_EQ(status_of(std::invalid_argument("stats: sorted must not be empty")), kExitIoError);
  EXPECT_EQ(status_of(std::logic_error("finish_sweep: pairs are pending")), kExitIoError);
  EXPECT_EQ(status_of(std::runtime_error("H5Fcreate failed")), kExitIoError);
  EXPECT_EQ(status_of(std::bad_alloc()), kExitIoError);
  EXPECT_EQ(exit_status(std::make_exception_ptr(42)), kExitIoError);
}

TEST(Errors, Messages) {
  const OutputError o("out.h5", "No space left on device");
  EXPECT_EQ(std::string(o.what()), "cannot write out.h5: No space left on device");
  EXPECT_EQ(o.path(), "out.h5");
  EXPECT_EQ(o.reason(), "No space left on device");
  EXPECT_EQ(std::string(OutputExists("a.h5").what()), "a.h5 exists: use --force to replace it");
  EXPECT_EQ(std::string(OutputExists("a.h5", "a.h5 exists: use --resume").what()),
            "a.h5 exists: use --resume");
  // DesignRefused is a refusal, its message unchanged.
  const DesignRefused d(DesignRefused::Kind::kUnreachable, "the reference cannot be reached");
  const RefusalError& r = d;
  EXPECT_EQ(std::string(r.what()), "the reference cannot be reached");
}

// ---------------------------------------------------------------------------------------
// Through the command line (report_error and exit_status).

class ErrorsCli : public test::TempDirTest {
protected:
  ErrorsCli() : TempDirTest("bipedmc_errors") {}
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  static std::string study(const char* name) {
    return (std::filesystem::path(BIPEDMC_SOURCE_DIR) / "studies" / name).string();
  }
};

TEST_F(ErrorsCli, ASampleCountTheDesignCannotDrawIsBadInputNamingTheStudy) {
  // studies/paper_tune.toml samples a Latin hypercube: N <= 2^40.
  const test::CliRun r = test::run("campaign " + study("paper_tune.toml") +
                                   " --samples 2000000000000 --quiet --out " + out("c.h5"));
  EXPECT_EQ(r.status, kExitBadInput) << r.output;
  EXPECT_EQ(r.output,
            "bipedmc: " + study("paper_tune.toml") + ": sampling: Latin hypercube needs N <= 2^40\n");
  EXPECT_FALSE(std::filesystem::exists(out("c.h5")));
}

TEST_F(ErrorsCli, AnOutputInAMissingDirectoryIsARefusalBeforeAnyWork) {
  // Checked before the simulation runs (cli/output_path.hpp): a refusal, 2, not a write failure.
  const test::CliRun s = test::run("simulate " + study("regression.toml") + " --out " + out("no/dir/s.h5"));
  EXPECT_EQ(s.status, kExitBadInput) << s.output;
  EXPECT_NE(s.output.find("bipedmc: --out " + out("no/dir/s.h5") + ": directory " + out("no/dir") +
                          " does not exist"),
            std::string::npos)
      << s.output;
  EXPECT_FALSE(std::filesystem::exists(out("no")));
}

TEST_F(ErrorsCli, AnInputThatCannotBeReadIsBadInput) {
  const test::CliRun m = test::run("merge " + out("m.h5") + " " + out("missing.h5"));
  EXPECT_EQ(m.status, kExitBadInput) << m.output;
  EXPECT_EQ(m.output.rfind("bipedmc: cannot merge: ", 0), 0u) << m.output;
  EXPECT_FALSE(std::filesystem::exists(out("m.h5")));
}

} // namespace
} // namespace bipedmc
