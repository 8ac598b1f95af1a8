// Running the bipedmc executable from a test, and a fresh directory per test for what it writes.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

namespace bipedmc::test {

struct CliRun {
  int status;         ///< exit status (-1 when the process did not exit normally)
  std::string output; ///< stdout and stderr
};

/// Runs `bipedmc ARGS` through the shell, stderr merged into stdout.
inline CliRun run(const std::string& args) {
  const std::string cmd = std::string(BIPEDMC_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe))
    out.append(buf, n);
  const int rc = pclose(pipe);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

/// Fixture with an empty directory dir_ per test (named after `prefix`, the process and the
/// test), removed afterwards.
class TempDirTest : public ::testing::Test {
protected:
  explicit TempDirTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + "_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  /// Writes `text` to dir_/name and returns its path.
  std::string write(const std::string& name, const std::string& text) {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::filesystem::path dir_;

private:
  std::string prefix_;
};

} // namespace bipedmc::test
