// write_file_atomically (src/exec/atomic_file.hpp): the target holds the old file or the whole
// new one; no temporary is left on any error path (a throwing writer included); no replacement
// without permission; HDF5 files created under the temporary name and kept open.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "base/errors.hpp"
#include "exec/atomic_file.hpp"
#include "io/hdf5_file.hpp"

namespace bipedmc {
namespace {

namespace fs = std::filesystem;

class AtomicFile : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("bipedmc_atomic_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  static std::string read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  fs::path dir_;
};

TEST_F(AtomicFile, WritesTheTextByteForByte) {
  const std::string text = std::string("line 1\r\nline 2\n\0 binary", 24);
  write_text_file_atomically(file("a.txt"), text, false);
  EXPECT_EQ(read(file("a.txt")), text);
  EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
}

TEST_F(AtomicFile, AThrowingWriterLeavesNoTemporaryAndTheOldFileUntouched) {
  write_text_file_atomically(file("a.txt"), "old", false);
  std::string seen;
  EXPECT_THROW(write_file_atomically(
                   file("a.txt"),
                   [&](const std::string& tmp) {
                     seen = tmp;
                     std::ofstream(tmp) << "half of the new";
                     throw std::logic_error("writer failed");
                   },
                   true),
               std::logic_error);                // rethrown unchanged
  EXPECT_EQ(fs::path(seen).parent_path(), dir_); // beside the target
  EXPECT_EQ(read(file("a.txt")), "old");
  EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
  // Also without an old file: nothing at all.
  EXPECT_THROW(write_file_atomically(
                   file("b.txt"), [](const std::string&) { throw std::runtime_error("no"); }, false),
               std::runtime_error);
  EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
}

TEST_F(AtomicFile, RefusesToReplaceWithoutPermission) {
  write_text_file_atomically(file("a.txt"), "old", false);
  bool called = false;
  try {
    write_file_atomically(
        file("a.txt"), [&](const std::string&) { called = true; }, false);
    FAIL() << "no refusal";
  } catch (const OutputExists& e) {
    EXPECT_EQ(e.path(), file("a.txt"));
    EXPECT_EQ(std::string(e.what()), file("a.txt") + " exists: use --force to replace it");
  }
  EXPECT_FALSE(called); // refused before any work
  EXPECT_EQ(read(file("a.txt")), "old");
  // A file that appears while the writer runs is kept too.
  EXPECT_THROW(write_file_atomically(
                   file("c.txt"),
                   [&](const std::string& tmp) {
                     std::ofstream(tmp) << "new";
                     std::ofstream(file("c.txt")) << "theirs";
                   },
                   false),
               OutputExists);
  EXPECT_EQ(read(file("c.txt")), "theirs");
  EXPECT_EQ(listing(), (std::vector<std::string>{"a.txt", "c.txt"}));
  // With permission it replaces.
  write_text_file_atomically(file("a.txt"), "new", true);
  EXPECT_EQ(read(file("a.txt")), "new");
  EXPECT_EQ(listing(), (std::vector<std::string>{"a.txt", "c.txt"}));
}

TEST_F(AtomicFile, AStaleTemporaryIsNeitherInTheWayNorDeleted) {
  // What an older bipedmc or a crashed run left: FILE.tmp, here a non-empty directory.
  fs::create_directories(file("a.txt.tmp/blocker"));
  write_text_file_atomically(file("a.txt"), "new", false);
  EXPECT_EQ(read(file("a.txt")), "new");
  EXPECT_TRUE(fs::is_directory(file("a.txt.tmp/blocker")));
}

TEST_F(AtomicFile, AMissingDirectoryIsAnOutputErrorNamingTheFile) {
  const std::string path = file("missing/sub/a.txt");
  try {
    write_text_file_atomically(path, "x", true);
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(std::string(e.what()), "cannot write " + path + ": " + e.reason());
  }
  EXPECT_TRUE(listing().empty());
}

TEST_F(AtomicFile, AnHdf5FileKeptOpenPastThePublication) {
  // As a campaign file: created under the temporary name, renamed, then written in place.
  std::unique_ptr<H5File> open;
  write_file_atomically(
      file("c.h5"),
      [&](const std::string& tmp) {
        open = std::make_unique<H5File>(H5File::create(tmp, H5File::Create::kTruncate));
        open->root().write_int_attribute("stage", 1);
        open->flush();
      },
      false);
  EXPECT_EQ(listing(), std::vector<std::string>{"c.h5"});
  open->root().write_int_attribute("later", 2); // after the rename, through the same handle
  open.reset();
  const H5File back = H5File::open(file("c.h5"));
  EXPECT_EQ(back.root().read_int_attribute("stage"), 1);
  EXPECT_EQ(back.root().read_int_attribute("later"), 2);
}

} // namespace
} // namespace bipedmc
