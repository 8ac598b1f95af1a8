// Running the bipedmc executable from a test (through the shell, or as a child process that
// can be signalled), and a fresh directory per test for what it writes.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace bipedmc::test {

using Args = std::vector<std::string>;

/// Temporary files a writer may have left beside `path`: every name in its directory that
/// starts with its file name followed by ".tmp" or ".worst_case.tmp" (write_file_atomically
/// names them "<path>.tmp.<pid>.<n>"; older versions used "<path>.tmp").
inline std::vector<std::string> temporaries_beside(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  const std::string name = p.filename().string();
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string f = entry.path().filename().string();
    for (const char* suffix : {".tmp", ".worst_case.tmp"}) {
      const std::string prefix = name + suffix;
      if (f.compare(0, prefix.size(), prefix) == 0) found.push_back(f);
    }
  }
  return found;
}

/// The whole content of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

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

// ---------------------------------------------------------------------------------------
// A child process

struct Outcome {
  int exit_code = -1;  ///< exit status, -1 when killed by a signal
  int term_signal = 0; ///< the signal that killed it, 0 when it exited
  std::string out, err;
  std::string all() const { return "stdout:\n" + out + "stderr:\n" + err; }
};

struct Child {
  pid_t pid = -1;
  std::filesystem::path out, err;
};

/// Starts BIPEDMC_BINARY with `args`: stdin /dev/null, stdout and stderr to files, SIGINT and
/// SIGTERM at their default action and unblocked (whatever the test runner's are).
inline Child start(const Args& args, const std::filesystem::path& log_stem, const Args& launcher = {}) {
  Child c{-1, log_stem.string() + ".out", log_stem.string() + ".err"};
  std::vector<std::string> strings = launcher; // e.g. mpirun -n 2 (launcher[0]: a full path)
  strings.push_back(BIPEDMC_BINARY);
  strings.insert(strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : strings)
    argv.push_back(s.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, c.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults, mask;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigemptyset(&mask);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setsigmask(&attr, &mask);
  short flags = POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK;
  if (!launcher.empty()) {
    // A launcher (mpirun) gets a session of its own: Open MPI puts every rank in a process
    // group of its own, but they stay in the launcher's session, so kill_group() finds them.
    flags |= POSIX_SPAWN_SETSID;
  }
  posix_spawnattr_setflags(&attr, flags);
  const int rc = posix_spawn(&c.pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << BIPEDMC_BINARY << ": " << std::strerror(rc);
    c.pid = -1;
  }
  return c;
}

/// Processes of session `sid` (field 6 of /proc/PID/stat).
inline std::vector<pid_t> session_members(pid_t sid) {
  std::vector<pid_t> pids;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(stat.substr(close + 2));
    std::string state;
    long ppid = 0, pgrp = 0, session = 0;
    fields >> state >> ppid >> pgrp >> session;
    if (session == sid && state != "Z") pids.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return pids;
}

/// SIGKILL to a launcher started by start(..., launcher) and to every rank of its session,
/// then waits until they are all gone.
inline void kill_group(const Child& c) {
  if (c.pid <= 0) return;
  for (pid_t p : session_members(c.pid))
    ::kill(p, SIGKILL);
  int status = 0;
  ::waitpid(c.pid, &status, 0);
  for (int k = 0; k < 200 && !session_members(c.pid).empty(); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
}

inline Outcome finish(const Child& c) {
  Outcome o;
  if (c.pid <= 0) return o;
  int status = 0;
  while (::waitpid(c.pid, &status, 0) < 0) {
    if (errno != EINTR) {
      ADD_FAILURE() << "waitpid: " << std::strerror(errno);
      return o;
    }
  }
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.term_signal = WTERMSIG(status);
  o.out = slurp(c.out);
  o.err = slurp(c.err);
  return o;
}

} // namespace bipedmc::test
