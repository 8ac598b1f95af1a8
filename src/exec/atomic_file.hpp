// Publishing an output file atomically: written under a temporary name beside the target,
// synced, then renamed onto it.  A crash, a SIGKILL or an exception at any point leaves
// either the old file (or none) or the complete new one under the target's name, never a
// half-written file.
#pragma once

#include <functional>
#include <string>

namespace bipedmc {

/// Calls writer(tmp) to write the whole file at `tmp`, a fresh name beside `path`
/// ("<path>.tmp.<pid>.<n>", created empty, mode 0666 & ~umask, so concurrent writers and stale
/// leftovers never collide), then fsyncs it, renames it onto `path` and fsyncs the directory
/// (best effort).  The writer may truncate and recreate the file (HDF5 does) and may keep it
/// open past the call — a campaign file is created this way and then filled in place; the
/// open handle then refers to `path`.
///
/// Without `overwrite`, refuses with OutputExists when `path` exists, both before the writer
/// runs and at the rename (a link that cannot replace: a file that appeared meanwhile is kept).
/// On every error path — the writer's exceptions included, which are rethrown unchanged — the
/// temporary file is removed (unlink: never a directory) and an existing `path` is untouched.
/// Throws OutputError (naming `path`) when the file cannot be created, synced or renamed.
void write_file_atomically(const std::string& path, const std::function<void(const std::string& tmp)>& writer,
                           bool overwrite);

/// write_file_atomically of `text`, byte for byte.
void write_text_file_atomically(const std::string& path, const std::string& text, bool overwrite);

} // namespace bipedmc
