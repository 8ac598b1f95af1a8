// Files as untrusted input (issue #31): damaged campaign files are refused (exit 2, one line
// naming the file and the dataset) or detected (`bipedmc verify`, exit 1), never crash a
// reader; a file of the earliest HDF5 format still reads, with a note that it cannot be
// checked for damage.
//
// The five byte-flip variants were made from its own 1000-sample file (Python
// random.seed(7), 20 random bytes each), which is not available here: the variants below are
// the same kind of damage, made deterministically (std::mt19937 seeded 7) from a small campaign
// computed by the test.
#include "campaign_test_util.hpp"

#include "io/hdf5_file.hpp"

namespace bipedmc {
namespace {

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<char>& bytes, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(size));
}

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// The paper's study (campaign block 8) with a small worst-case search: /worst_case holds runs.
std::string searched_text() {
  return with_key(with_key(paper_text(), "campaign", "worst_case_starts", "1"), "campaign",
                  "worst_case_evaluations", "6");
}

class UntrustedFiles : public CampaignTest {
protected:
  /// A complete checksummed campaign of 48 samples with a stored search, computed once.
  std::string campaign() {
    static const fs::path file = reference(study_file("paper_searched", searched_text()), 48);
    const std::string copy = path("good.h5");
    fs::copy_file(file, copy, fs::copy_options::overwrite_existing);
    return copy;
  }

  /// Every reading command on `file` (and `compare good file`); none may die of a signal, every
  /// refusal is one line.  Returns the exit statuses by command.
  std::map<std::string, int> read_with_every_command(const std::string& good, const std::string& file) {
    std::map<std::string, int> codes;
    const std::vector<std::pair<std::string, Args>> commands = {
        {"report", {"report", file, "--no-search"}},
        {"search", {"search", file, "--threads", "1"}},
        {"simulate --from", {"simulate", "--from", file, "--sample", "3", "--out", path("replay.h5")}},
        {"compare", {"compare", good, file}},
        {"verify", {"verify", file}},
        {"merge", {"merge", path("merged.h5"), file, "--force", "--no-search"}},
        {"campaign --resume",
         {"campaign", study_file("paper_searched", searched_text()), "--samples", "48", "--threads", "1",
          "--quiet", "--resume", "--out", file}},
    };
    for (const auto& [name, args] : commands) {
      const std::string scratch = path("scratch.h5");
      std::string target = file;
      Args a = args;
      if (name == "search" || name == "campaign --resume") { // they write into the file: a copy
        fs::copy_file(file, scratch, fs::copy_options::overwrite_existing);
        std::replace(a.begin(), a.end(), target, scratch);
      }
      const Outcome o = run(a);
      EXPECT_EQ(o.term_signal, 0) << name << " died of signal " << o.term_signal << "\n" << o.all();
      if (o.exit_code == 2 || o.exit_code == 3)
        EXPECT_EQ(lines(o.err), 1u) << name << " refused in more than one line\n" << o.all();
      codes[name] = o.exit_code;
    }
    return codes;
  }

  /// Rewrites dataset `name` of `file` through HDF5 (so that its checksums stay right: the
  /// damage is in the values, which only validation can find).
  static void rewrite_ints(const std::string& file, const std::string& name,
                           const std::function<void(std::vector<std::int64_t>&)>& change) {
    H5File f = H5File::open(file, H5File::Access::kReadWrite);
    {
      H5Dataset d = f.root().open_dataset(name);
      H5Array<std::int64_t> v = d.read_ints();
      change(v.values);
      d.write_rows(0, v.values.data(), v.rows(), v.cols());
    }
    f.close();
  }
};

TEST_F(UntrustedFiles, FiveByteFlipVariantsAndAHalfTruncationAreRefusedOrDetectedNeverACrash) {
  const std::string good = campaign();
  const std::vector<char> bytes = bytes_of(good);
  ASSERT_GT(bytes.size(), 1000u);
  std::mt19937 gen(7);
  for (int variant = 0; variant < 5; ++variant) {
    std::vector<char> bad = bytes;
    for (int k = 0; k < 20; ++k) {
      const std::size_t at = std::uniform_int_distribution<std::size_t>(0, bad.size() - 1)(gen);
      bad[at] = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(gen));
    }
    const std::string file = path("variant" + std::to_string(variant) + ".h5");
    write_bytes(file, bad, bad.size());
    SCOPED_TRACE("variant " + std::to_string(variant));
    const std::map<std::string, int> codes = read_with_every_command(good, file);
    // Detected: verify finds it (1) or cannot read the file (2).
    EXPECT_TRUE(codes.at("verify") == 1 || codes.at("verify") == 2) << codes.at("verify");
    // merge and --resume verify their inputs first: a damaged file is refused.
    EXPECT_EQ(codes.at("merge"), 2);
    EXPECT_EQ(codes.at("campaign --resume"), 2);
  }
  const std::string half = path("half.h5");
  write_bytes(half, bytes, bytes.size() / 2);
  const std::map<std::string, int> codes = read_with_every_command(good, half);
  for (const auto& [name, code] : codes)
    EXPECT_EQ(code, 2) << name << " on a file cut in half";
}

TEST_F(UntrustedFiles, AStatusCodeOutOfRangeIsRefusedWithTheDatasetNamed) {
  const std::string file = campaign();
  rewrite_ints(file, "samples/status", [](std::vector<std::int64_t>& v) { v[5] = 63744; });
  for (const Args& args :
       {Args{"report", file, "--no-search"}, Args{"simulate", "--from", file, "--sample", "1"}}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_NE(o.err.find("/samples/status"), std::string::npos) << o.all();
    EXPECT_NE(o.err.find(file), std::string::npos) << o.all();
    EXPECT_EQ(lines(o.err), 1u) << o.all();
  }
  const Outcome v = run({"verify", file});
  EXPECT_EQ(v.exit_code, 1) << v.all();
  EXPECT_NE(v.out.find("/samples/status: code 63744 of sample 5"), std::string::npos) << v.all();
}

TEST_F(UntrustedFiles, ANegativeSampleIndexIsRefusedWithTheDatasetNamed) {
  const std::string file = campaign();
  std::string objective;
  {
    const H5File f = H5File::open(file);
    objective = f.root().open_group("worst_case").read_strings_attribute("objectives").at(0);
    ASSERT_GT(f.root().open_group("worst_case/" + objective).read_int_attribute("runs"), 0);
  }
  const std::string name = "worst_case/" + objective + "/start_sample";
  rewrite_ints(file, name, [](std::vector<std::int64_t>& v) { v[0] = -7; });
  const Outcome o = run({"report", file});
  EXPECT_EQ(o.exit_code, 2) << o.all();
  EXPECT_NE(o.err.find("/" + name + ": sample -7 is outside"), std::string::npos) << o.all();
  EXPECT_EQ(lines(o.err), 1u) << o.all();
  const Outcome v = run({"verify", file});
  EXPECT_EQ(v.exit_code, 1) << v.all();
  EXPECT_NE(v.out.find("/" + name), std::string::npos) << v.all();
}

TEST_F(UntrustedFiles, AMetricOfTheWrongShapeIsRefusedWithTheDatasetNamed) {
  const std::string file = campaign();
  {
    H5File f = H5File::open(file, H5File::Access::kReadWrite);
    {
      H5Group root = f.root();
      const H5Array<double> v = root.read_doubles("metrics/peak_tau");
      ASSERT_EQ(H5Ldelete(root.id(), "metrics/peak_tau", H5P_DEFAULT), 0);
      root.write_dataset("metrics/peak_tau", v.values.data(), v.rows() - 7, v.cols());
    }
    f.close();
  }
  for (const Args& args : {Args{"report", file}, Args{"compare", file, file}}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.exit_code, 2) << o.all();
    EXPECT_NE(o.err.find("/metrics/peak_tau"), std::string::npos) << o.all();
    EXPECT_EQ(lines(o.err), 1u) << o.all();
  }
  const Outcome v = run({"verify", file});
  EXPECT_EQ(v.exit_code, 1) << v.all();
  EXPECT_NE(v.out.find("/metrics/peak_tau: shape 41 x 6, not 48 x 6"), std::string::npos) << v.all();
}

TEST_F(UntrustedFiles, AnOldFormatFileStillReportsWithTheNote) {
  const std::string file = path("old.h5");
  fs::copy_file(fs::path(BIPEDMC_SOURCE_DIR) / "results" / "regression_baseline.h5", file);
  const Outcome o = run({"report", file});
  EXPECT_EQ(o.exit_code, 0) << o.all();
  EXPECT_NE(o.err.find("note: " + file +
                       " is of the earliest HDF5 format (written before bipedmc checksummed its files): it "
                       "cannot be checked for damage"),
            std::string::npos)
      << o.all();
  EXPECT_EQ(lines(o.err), 1u) << o.all();
  // A new file has no such note.
  const Outcome n = run({"report", campaign(), "--no-search"});
  EXPECT_EQ(n.exit_code, 0) << n.all();
  EXPECT_EQ(n.err.find("cannot be checked for damage"), std::string::npos) << n.all();
}

// A file written before string attributes were fixed-length keeps their text in the global
// heap (no checksum): a damaged object size there is a refusal by every reader, never a crash
// (the heap is walked before HDF5 reads a variable-length string).
TEST_F(UntrustedFiles, ADamagedGlobalHeapOfAnOldFileIsRefusedNeverACrash) {
  const std::string old = path("old.h5");
  fs::copy_file(fs::path(BIPEDMC_SOURCE_DIR) / "results" / "regression_baseline.h5", old);
  const std::vector<char> good = bytes_of(old);
  const std::string all(good.begin(), good.end());
  const std::size_t at = all.find(std::string("GCOL\x01", 5));
  ASSERT_NE(at, std::string::npos) << "the committed old file has no global heap";
  // The size of the collection's first object made far too large (HDF5 would copy gigabytes:
  // H5File::open's probe dies of it) or a few kB too large (a copy past the buffer that need not
  // crash: the walk of the heap finds it).
  for (const int byte : {3, 1}) {
    SCOPED_TRACE("byte " + std::to_string(byte) + " of the object size");
    std::vector<char> bytes = good;
    bytes[at + 16 + 8 + static_cast<std::size_t>(byte)] = '\x20';
    const std::string bad = path("old_heap.h5");
    write_bytes(bad, bytes, bytes.size());
    for (const Args& args : {Args{"report", bad, "--no-search"}, Args{"compare", old, bad},
                             Args{"simulate", "--from", bad, "--sample", "1", "--out", path("r.h5")}}) {
      const Outcome o = run(args);
      EXPECT_EQ(o.term_signal, 0) << o.all();
      EXPECT_EQ(o.exit_code, 2) << o.all();
      std::istringstream err(o.err);
      std::size_t refusals = 0; // the old-format notes aside
      for (std::string line; std::getline(err, line);)
        refusals += line.rfind("bipedmc: note:", 0) != 0 && line.find(bad) != std::string::npos;
      EXPECT_EQ(refusals, 1u) << o.all();
    }
    const Outcome v = run({"verify", bad});
    EXPECT_TRUE(v.exit_code == 1 || v.exit_code == 2) << v.all();
    EXPECT_EQ(v.term_signal, 0) << v.all();
  }
}

TEST_F(UntrustedFiles, VerifyPassesOnEveryCommittedFile) {
  long files = 0;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(BIPEDMC_SOURCE_DIR) / "results")) {
    if (e.path().extension() != ".h5") continue;
    ++files;
    const Outcome o = run({"verify", e.path().string()});
    EXPECT_EQ(o.exit_code, 0) << e.path() << "\n" << o.all();
    EXPECT_NE(o.out.find(": sound"), std::string::npos) << o.all();
  }
  EXPECT_GE(files, 10);
}

// String attributes are fixed-length strings in their object's header (issue #31), which the
// 1.10 format checksums: one flipped byte of a description, a unit or the study text is damage
// that every reader of the object refuses (exit 2, one line) and verify finds.  (Written
// variable-length, the text was in the global heap, without checksum: the flipped byte was read
// as text.)
TEST_F(UntrustedFiles, AFlippedByteInAStringAttributeIsRefusedOrDetectedNeverACrash) {
  const std::string good = campaign();
  std::vector<std::pair<std::string, std::string>> texts; // where, text
  {
    const H5File f = H5File::open(good);
    const H5Group root = f.root();
    texts.emplace_back("/samples/status@description",
                       root.open_dataset("samples/status").read_string_attribute("description"));
    texts.emplace_back("/metrics/peak_tau@description",
                       root.open_dataset("metrics/peak_tau").read_string_attribute("description"));
    texts.emplace_back("/@study_text", root.read_string_attribute("study_text").substr(0, 40));
  }
  const std::vector<char> bytes = bytes_of(good);
  const std::string all(bytes.begin(), bytes.end());
  for (const auto& [where, text] : texts) {
    SCOPED_TRACE(where);
    ASSERT_GE(text.size(), 10u);
    const std::size_t at = all.find(text);
    ASSERT_NE(at, std::string::npos);
    std::vector<char> bad = bytes;
    bad[at + text.size() / 2] = static_cast<char>(bad[at + text.size() / 2] ^ 0x01);
    const std::string file = path("text.h5");
    write_bytes(file, bad, bad.size());
    const std::map<std::string, int> codes = read_with_every_command(good, file);
    EXPECT_EQ(codes.at("report"), 2);
    EXPECT_TRUE(codes.at("verify") == 1 || codes.at("verify") == 2) << codes.at("verify");
    EXPECT_EQ(codes.at("merge"), 2);
    EXPECT_EQ(codes.at("campaign --resume"), 2);
    const Outcome v = run({"verify", file});
    EXPECT_NE(v.all().find("checksum"), std::string::npos) << v.all();
  }
}

/// File address of the first chunk of dataset `name` (its data, Fletcher-32 included) and of its
/// object header.
std::pair<haddr_t, haddr_t> addresses(const std::string& file, const std::string& name) {
  const H5File f = H5File::open(file);
  const H5Dataset d = f.root().open_dataset(name);
  haddr_t chunk = HADDR_UNDEF;
  unsigned mask = 0;
  hsize_t size = 0;
  const H5Id space(H5Dget_space(d.id()), H5Sclose);
  EXPECT_GE(H5Dget_chunk_info(d.id(), space.get(), 0, nullptr, &mask, &chunk, &size), 0) << name;
  H5O_info_t info;
  EXPECT_GE(H5Oget_info2(d.id(), &info, H5O_INFO_BASIC), 0) << name;
  return {chunk, info.addr};
}

TEST_F(UntrustedFiles, VerifyCatchesOneFlippedByteInEachDatasetClass) {
  const std::string good = campaign();
  std::string objective;
  {
    const H5File f = H5File::open(good);
    objective = f.root().open_group("worst_case").read_strings_attribute("objectives").at(0);
  }
  // The classes of a campaign file: the sampled points, statuses, messages, metrics, the study's
  // configuration, the structured corners and the search's runs; then a simulation file.
  std::vector<std::pair<std::string, std::string>> cases;
  for (const char* name : {"samples/perturbation", "samples/initial_error", "samples/status",
                           "samples/message", "metrics/peak_tau", "metrics/mu_required", "uncertainty/m",
                           "worst_case/corners/points", "worst_case/corners/status"})
    cases.emplace_back(good, name);
  for (const std::string name : {"best_point", "start_sample", "metrics/max_abs_e"})
    cases.emplace_back(good, "worst_case/" + objective + "/" + name);
  const std::string sim = path("sim.h5");
  ASSERT_EQ(run({"simulate", study_file("paper_searched", searched_text()), "--out", sim}).exit_code, 0);
  for (const char* name : {"trajectory/e", "trajectory/T", "controller/Lambda"})
    if (H5File::open(sim).root().contains(name)) cases.emplace_back(sim, name);
  ASSERT_GE(cases.size(), 13u);
  const Outcome sound = run({"verify", sim});
  EXPECT_EQ(sound.exit_code, 0) << sound.all();
  for (const auto& [file, name] : cases) {
    const auto [chunk, header] = addresses(file, name);
    ASSERT_NE(chunk, HADDR_UNDEF) << name << " has no chunk (not checksummed)";
    for (const auto& [what, at] :
         {std::make_pair("data", chunk + 3), std::make_pair("header", header + 20)}) {
      std::vector<char> bytes = bytes_of(file);
      ASSERT_LT(at, bytes.size());
      bytes[at] = static_cast<char>(bytes[at] ^ 0x10);
      const std::string bad = path("flipped.h5");
      write_bytes(bad, bytes, bytes.size());
      const Outcome v = run({"verify", bad});
      EXPECT_EQ(v.exit_code, 1) << name << " " << what << "\n" << v.all();
      EXPECT_NE(v.out.find("/" + name), std::string::npos) << name << " " << what << "\n" << v.all();
      EXPECT_EQ(v.term_signal, 0);
    }
  }
}

/// File address of chunk `index` of dataset `name`.
haddr_t chunk_address(const std::string& file, const std::string& name, hsize_t index) {
  const H5File f = H5File::open(file);
  const H5Dataset d = f.root().open_dataset(name);
  haddr_t chunk = HADDR_UNDEF;
  unsigned mask = 0;
  hsize_t size = 0;
  const H5Id space(H5Dget_space(d.id()), H5Sclose);
  EXPECT_GE(H5Dget_chunk_info(d.id(), space.get(), index, nullptr, &mask, &chunk, &size), 0) << name;
  return chunk;
}

// A process killed while it writes a chunk leaves it failing its checksum.  campaign --resume
// computes the rows of such a chunk of the datasets a run writes again (they were not finished),
// says so in one line, and gives the uninterrupted file; verify still finds the torn chunk; any
// other damage is refused with the file untouched.
TEST_F(UntrustedFiles, ATornChunkOfAKilledWriteIsComputedAgainOnResume) {
  const std::string study = study_file("paper", paper_text());
  const long n = 96; // block 8: chunks of 64 rows, rows 64..95 in the last (an edge chunk)
  const fs::path ref = reference(study, n);
  const std::string partial = path("partial.h5");
  fs::copy_file(ref, partial);
  // The file of a run stopped before it wrote rows 64..95: pending, as a new file holds them.
  {
    H5File f = H5File::open(partial, H5File::Access::kReadWrite);
    {
      H5Group root = f.root();
      const std::vector<std::int64_t> pending(32, -1);
      root.open_dataset("samples/status").write_rows(64, pending.data(), 32, 1);
      for (const MetricInfo& m : kMetrics) {
        const std::vector<double> nan(32 * static_cast<std::size_t>(m.cols), std::nan(""));
        root.open_dataset(std::string("metrics/") + m.name)
            .write_rows(64, nan.data(), 32, static_cast<hsize_t>(m.cols));
      }
      root.open_dataset("samples/message").write_string_rows(64, std::vector<std::string>(32, ""));
      root.write_int_attribute("complete", 0);
    }
    f.close();
  }
  // Killed while writing the last chunk of /metrics/peak_tau: a part of it new bytes.
  const auto torn = [&](const std::string& name, const std::string& out) {
    const haddr_t at = chunk_address(partial, name, 1);
    std::vector<char> bytes = bytes_of(partial);
    EXPECT_LT(at + 140, bytes.size());
    for (haddr_t k = at + 100; k < at + 140 && k < bytes.size(); ++k)
      bytes[k] = static_cast<char>(bytes[k] ^ 0x5a);
    write_bytes(out, bytes, bytes.size());
  };
  const std::string file = path("torn.h5");
  torn("metrics/peak_tau", file);
  const Outcome v = run({"verify", file});
  EXPECT_EQ(v.exit_code, 1) << v.all();
  EXPECT_NE(v.out.find("/metrics/peak_tau"), std::string::npos) << v.all();
  const Args resume{"campaign", study,     "--samples", std::to_string(n), "--threads",
                    "2",        "--quiet", "--resume",  "--out",           file};
  const Outcome r = run(resume);
  ASSERT_EQ(r.exit_code, 0) << r.all();
  EXPECT_NE(r.err.find("note: " + file +
                       ": rows 64..95 (32 samples) failed their checksum (a write cut short): "
                       "computed again"),
            std::string::npos)
      << r.all();
  EXPECT_EQ(lines(r.err), 1u) << r.all();
  EXPECT_NE(r.out.find("96 of 96 done (32 computed by this run"), std::string::npos) << r.all();
  expect_same_campaign(ref, file);
  EXPECT_EQ(run({"verify", file}).exit_code, 0);
  // A torn status chunk: the same.
  const std::string status_torn = path("status_torn.h5");
  torn("samples/status", status_torn);
  Args resume_status = resume;
  resume_status.back() = status_torn;
  const Outcome rs = run(resume_status);
  ASSERT_EQ(rs.exit_code, 0) << rs.all();
  expect_same_campaign(ref, status_torn);
  // A damaged chunk of what the file was created with (the sampled points) is no torn write:
  // refused, the file untouched.
  const std::string other = path("other.h5");
  torn("samples/perturbation", other);
  const std::vector<char> before = bytes_of(other);
  Args resume_other = resume;
  resume_other.back() = other;
  const Outcome ro = run(resume_other);
  EXPECT_EQ(ro.exit_code, 2) << ro.all();
  EXPECT_NE(ro.err.find("/samples/perturbation"), std::string::npos) << ro.all();
  EXPECT_EQ(lines(ro.err), 1u) << ro.all();
  EXPECT_EQ(bytes_of(other), before);
}

} // namespace
} // namespace bipedmc
