#include "exec/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "base/errors.hpp"

namespace bipedmc {

namespace {

std::string directory_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

bool exists(const std::string& path) {
  struct stat st;
  return ::lstat(path.c_str(), &st) == 0;
}

/// Creates a fresh empty file "<path>.tmp.<pid>.<n>" (O_EXCL: never someone else's) and
/// returns its name.  The counter makes names unique within the process, the pid across the
/// live processes; a leftover of a crashed run with the same name is skipped.
std::string create_temporary(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::string stem = path + ".tmp." + std::to_string(::getpid()) + ".";
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const std::string tmp = stem + std::to_string(counter++);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return tmp;
    }
    if (errno != EEXIST) throw OutputError(path, std::strerror(errno));
  }
  throw OutputError(path, "no free temporary name " + stem + "*");
}

void sync_file(const std::string& tmp, const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (!ok) throw OutputError(path, std::string("cannot sync ") + tmp + ": " + std::strerror(err));
}

/// Durability of the rename; best effort (some file systems refuse fsync on a directory).
void sync_directory(const std::string& path) {
  const int fd = ::open(directory_of(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

/// Moves tmp onto path.  Without overwrite, a hard link publishes it only if path does not
/// exist (atomic, unlike a check then a rename); where links are not supported the check and
/// the rename are as close as it gets.
void publish(const std::string& tmp, const std::string& path, bool overwrite) {
  if (!overwrite) {
    if (::link(tmp.c_str(), path.c_str()) == 0) {
      ::unlink(tmp.c_str());
      return;
    }
    const int err = errno;
    if (err == EEXIST) throw OutputExists(path);
    if (err != EPERM && err != EOPNOTSUPP && err != ENOSYS && err != EMLINK && err != EXDEV)
      throw OutputError(path, std::string("cannot link ") + tmp + ": " + std::strerror(err));
    if (exists(path)) throw OutputExists(path);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw OutputError(path, std::string("cannot rename ") + tmp + ": " + std::strerror(errno));
}

/// The signal DeferKillingSignals held back (0: none).
volatile std::sig_atomic_t g_deferred_signal = 0;
extern "C" void remember_signal(int sig) {
  g_deferred_signal = sig;
}

/// While it lives, SIGINT, SIGTERM and SIGHUP are held back if they would kill the process
/// (their action is the default: no StopSignalGuard is installed, e.g. `simulate`, `design`)
/// and re-raised, with the default action, when it ends: a signal during the write then
/// arrives once the file is published (or its temporary removed), never leaving FILE.tmp.*
/// behind.  A process-wide handler, not a thread mask, since any thread may take the signal.
/// With a guard installed the signals only set the stop flag, which long writers poll.
class DeferKillingSignals {
public:
  DeferKillingSignals() {
    for (size_t k = 0; k < kSignals.size(); ++k) {
      struct sigaction current;
      if (::sigaction(kSignals[k], nullptr, &current) != 0 || current.sa_handler != SIG_DFL) continue;
      struct sigaction hold {};
      hold.sa_handler = remember_signal;
      sigemptyset(&hold.sa_mask);
      installed_[k] = ::sigaction(kSignals[k], &hold, nullptr) == 0;
    }
  }
  ~DeferKillingSignals() {
    for (size_t k = 0; k < kSignals.size(); ++k) {
      if (installed_[k]) ::signal(kSignals[k], SIG_DFL);
    }
    const int sig = g_deferred_signal;
    if (sig != 0) {
      g_deferred_signal = 0;
      ::raise(sig); // the default action now: the process ends as the signal asked
    }
  }
  DeferKillingSignals(const DeferKillingSignals&) = delete;
  DeferKillingSignals& operator=(const DeferKillingSignals&) = delete;

private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<bool, 3> installed_{};
};

} // namespace

void write_file_atomically(const std::string& path, const std::function<void(const std::string& tmp)>& writer,
                           bool overwrite) {
  if (!overwrite && exists(path)) throw OutputExists(path); // before any work or any file
  const DeferKillingSignals defer;
  const std::string tmp = create_temporary(path);
  try {
    writer(tmp);
    sync_file(tmp, path);
    publish(tmp, path, overwrite);
  } catch (...) {
    ::unlink(tmp.c_str()); // not remove(): never delete a directory that happens to carry the name
    throw;
  }
  sync_directory(path);
}

void write_text_file_atomically(const std::string& path, const std::string& text, bool overwrite) {
  write_file_atomically(
      path,
      [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        if (!out.flush()) throw OutputError(path, std::strerror(errno));
      },
      overwrite);
}

} // namespace bipedmc
