#include "exec/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "exec/errors.hpp"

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

} // namespace

void write_file_atomically(const std::string& path, const std::function<void(const std::string& tmp)>& writer,
                           bool overwrite) {
  if (!overwrite && exists(path)) throw OutputExists(path); // before any work or any file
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
