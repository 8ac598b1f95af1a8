// Shared helpers of the end-to-end campaign tests (test_campaign.cpp, test_mpi.cpp): study
// variants, running the binary as a signalable child process, and bitwise comparison of
// campaign files.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "cli_test_util.hpp"
#include "io/hdf5_file.hpp"
#include "io/study_file.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {
namespace {

namespace fs = std::filesystem;
using test::Args;
using test::slurp;

// ---------------------------------------------------------------------------------------
// Files and study texts

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// `text` with `key = value` in table [section]: the key's line replaced, or the line added at
/// the end of the table (a new table at the end of the text when there is none).  TOML forbids
/// repeating a table or a key, so variants of a study are made this way.
std::string with_key(const std::string& text, const std::string& section, const std::string& key,
                     const std::string& value) {
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
      lines.push_back(line);
  }
  const std::string header = "[" + section + "]";
  const std::regex key_line("^\\s*" + key + "\\s*=.*$");
  const std::string entry = key + " = " + value;
  size_t begin = lines.size();
  for (size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].rfind(header, 0) == 0) begin = k;
  }
  if (begin == lines.size()) {
    lines.push_back("");
    lines.push_back(header);
    lines.push_back(entry);
  } else {
    size_t end = begin + 1;
    while (end < lines.size() && lines[end].rfind("[", 0) != 0)
      ++end;
    bool replaced = false;
    for (size_t k = begin + 1; k < end && !replaced; ++k) {
      if (std::regex_match(lines[k], key_line)) lines[k] = entry, replaced = true;
    }
    if (!replaced) {
      size_t last = end;
      while (last > begin + 1 && lines[last - 1].find_first_not_of(" \t") == std::string::npos)
        --last;
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(last), entry);
    }
  }
  std::string out;
  for (const std::string& line : lines)
    out += line + "\n";
  return out;
}

/// studies/paper.toml (the LHS campaign over the paper's one-sided box) with 8 samples a block.
/// The integrator runs at 1e-11 instead of the default 1e-7, so that a sample costs ~20 ms of one
/// core: the signal and kill tests need a campaign that is still running when they strike.
/// worst_case_starts = 0: the search phase runs and is stored, but spends no simulation (the
/// paper's 3 x 2 x 200 would dominate these tests; test_report.cpp searches for real).
std::string paper_text() {
  static const std::string text =
      with_key(with_key(with_key(with_key(slurp(fs::path(BIPEDMC_SOURCE_DIR) / "studies" / "paper.toml"),
                                          "campaign", "block", "8"),
                                 "integrator", "abs_tol", "1e-11"),
                        "integrator", "rel_tol", "1e-11"),
               "campaign", "worst_case_starts", "0");
  return text;
}

/// The paper's study with its controller, but the plant varied in a large symmetric box: some
/// legs cannot reach (unreachable at t = 0), some straighten a knee (singular during the DSP).
[[maybe_unused]] std::string failing_text() {
  std::string t = paper_text();
  t = with_key(t, "uncertainty", "mode", "\"plant_variation\"");
  t = with_key(t, "uncertainty", "side", "\"symmetric\"");
  t = with_key(t, "uncertainty", "l", "0.3");
  t = with_key(t, "campaign", "design", "\"random\"");
  return t;
}

/// Directory shared by every test of this process (the studies live there so that every run
/// stores the same study_path); removed at the end.
const fs::path& shared_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("bipedmc_campaign_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

class SharedDirCleanup : public ::testing::Environment {
public:
  void TearDown() override { fs::remove_all(shared_dir()); }
};
const ::testing::Environment* const g_cleanup = ::testing::AddGlobalTestEnvironment(new SharedDirCleanup);

/// Writes shared_dir()/<name>.toml; returns its path.
std::string study_file(const std::string& name, const std::string& text) {
  const fs::path p = shared_dir() / (name + ".toml");
  if (!fs::exists(p) || slurp(p) != text) write_text(p, text);
  return p.string();
}

// ---------------------------------------------------------------------------------------
// Running the binary (tests/cli_test_util.hpp)

using test::Child;
using test::finish;
using test::kill_group;
using test::Outcome;
using test::session_members;
using test::start;

std::string quoted(const Args& args) {
  std::string s = "bipedmc";
  for (const std::string& a : args)
    s += " " + a;
  return s;
}

// ---------------------------------------------------------------------------------------
// Reading campaign files

/// One dataset's shape, element class and size, and raw bytes (no conversion).
struct RawDataset {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t element_size = 0;
  std::vector<unsigned char> bytes;
  size_t rows() const { return dims.empty() ? 1 : static_cast<size_t>(dims[0]); }
  size_t row_bytes() const { return rows() == 0 ? 0 : bytes.size() / rows(); }
};

herr_t collect_dataset(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  if (info->type != H5L_TYPE_HARD) return 0;
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0) return -1;
  if (H5Iget_type(obj) == H5I_DATASET) static_cast<std::vector<std::string>*>(data)->push_back(name);
  H5Oclose(obj);
  return 0;
}

/// Every dataset of a file by path ("samples/status", "metrics/max_abs_e", "uncertainty/m" ...).
std::map<std::string, RawDataset> read_datasets(const fs::path& path) {
  std::map<std::string, RawDataset> out;
  const H5File file = H5File::open(path.string(), H5File::Access::kReadOnly);
  const H5Group root = file.root();
  std::vector<std::string> names;
  if (H5Lvisit(root.id(), H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &names) < 0) {
    ADD_FAILURE() << "cannot list the datasets of " << path;
    return out;
  }
  for (const std::string& name : names) {
    RawDataset& d = out[name];
    const H5Id set(H5Dopen2(root.id(), name.c_str(), H5P_DEFAULT), H5Dclose);
    const H5Id type(H5Dget_type(set.get()), H5Tclose);
    const H5Id space(H5Dget_space(set.get()), H5Sclose);
    d.dims.resize(static_cast<size_t>(std::max(0, H5Sget_simple_extent_ndims(space.get()))));
    H5Sget_simple_extent_dims(space.get(), d.dims.data(), nullptr);
    d.type_class = H5Tget_class(type.get());
    d.element_size = H5Tget_size(type.get());
    if (H5Tis_variable_str(type.get()) > 0) {
      ADD_FAILURE() << name << " in " << path << " is a variable-length string dataset";
      continue;
    }
    const auto points = static_cast<size_t>(H5Sget_simple_extent_npoints(space.get()));
    d.bytes.resize(points * d.element_size);
    if (points > 0 && H5Dread(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, d.bytes.data()) < 0) {
      ADD_FAILURE() << "cannot read " << name << " in " << path;
    }
  }
  return out;
}

double double_at(const RawDataset& d, size_t k) {
  double v;
  std::memcpy(&v, d.bytes.data() + k * sizeof v, sizeof v);
  return v;
}

std::string element_text(const RawDataset& d, size_t k) {
  std::ostringstream s;
  s.precision(17);
  if (d.type_class == H5T_FLOAT && d.element_size == 8) {
    s << double_at(d, k);
  } else if (d.type_class == H5T_INTEGER && d.element_size == 8) {
    std::int64_t v;
    std::memcpy(&v, d.bytes.data() + k * sizeof v, sizeof v);
    s << v;
  } else {
    s << '"'
      << std::string(reinterpret_cast<const char*>(d.bytes.data() + k * d.element_size), d.element_size)
             .c_str()
      << '"';
  }
  return s.str();
}

/// Index of the first element where the two differ bitwise in [first, last) elements, or last.
size_t first_difference(const RawDataset& a, const RawDataset& b, size_t first, size_t last) {
  const size_t w = a.element_size;
  for (size_t k = first; k < last; ++k) {
    if (std::memcmp(a.bytes.data() + k * w, b.bytes.data() + k * w, w) != 0) return k;
  }
  return last;
}

constexpr char kWallTimeDataset[] = "metrics/wall_time";

[[maybe_unused]] std::vector<std::int64_t> status_of(const fs::path& p) {
  return CampaignFile::open_read(p.string()).read_all_status();
}

[[maybe_unused]] long done_of(const std::vector<std::int64_t>& status) {
  return static_cast<long>(
      std::count_if(status.begin(), status.end(), [](std::int64_t s) { return s != -1; }));
}

/// The two files have the same datasets, bit for bit, /metrics/wall_time excepted (where only
/// the shape and finiteness of the done samples must agree), and the same campaign identity.
[[maybe_unused]] void expect_same_campaign(const fs::path& expected, const fs::path& actual) {
  SCOPED_TRACE("expected " + expected.string() + ", actual " + actual.string());
  const auto a = read_datasets(expected), b = read_datasets(actual);
  std::vector<std::string> names_a, names_b;
  for (const auto& kv : a)
    names_a.push_back(kv.first);
  for (const auto& kv : b)
    names_b.push_back(kv.first);
  ASSERT_GE(names_a.size(), 4u + kNumMetrics) << "too few datasets in " << expected;
  ASSERT_TRUE(a.count("samples/status") && a.count("samples/message") && a.count("metrics/max_abs_e"));
  ASSERT_EQ(names_a, names_b) << "the files do not have the same datasets";
  for (const auto& [name, da] : a) {
    const RawDataset& db = b.at(name);
    ASSERT_EQ(da.dims, db.dims) << name;
    ASSERT_EQ(da.type_class, db.type_class) << name;
    ASSERT_EQ(da.element_size, db.element_size) << name;
    ASSERT_EQ(da.bytes.size(), db.bytes.size()) << name;
    if (name == kWallTimeDataset) {
      for (size_t k = 0; k < da.bytes.size() / 8; ++k) {
        EXPECT_EQ(std::isfinite(double_at(da, k)), std::isfinite(double_at(db, k))) << name << " row " << k;
      }
      continue;
    }
    const size_t n = da.bytes.size() / std::max<size_t>(1, da.element_size);
    const size_t k = first_difference(da, db, 0, n);
    const size_t cols = da.dims.size() < 2 ? 1 : static_cast<size_t>(da.dims[1]);
    EXPECT_EQ(k, n) << "/" << name << " differs first at row " << k / cols << ", column " << k % cols << ": "
                    << element_text(da, k) << " expected, " << element_text(db, k) << " found";
  }
  const H5File fa = H5File::open(expected.string()), fb = H5File::open(actual.string());
  const H5Group ra = fa.root(), rb = fb.root();
  for (const char* attr : {"tool", "kind", "study_name", "study_text", "study_path", "study_hash", "seed",
                           "design", "mode", "shard"}) {
    EXPECT_EQ(ra.read_string_attribute(attr), rb.read_string_attribute(attr)) << "root attribute " << attr;
  }
  for (const char* attr : {"samples", "complete"}) {
    EXPECT_EQ(ra.read_int_attribute(attr), rb.read_int_attribute(attr)) << "root attribute " << attr;
  }
}

/// `partial` belongs to the campaign of the complete file `reference`: every sample's
/// perturbation is there, every done sample's row equals the reference bit for bit (status,
/// message, metrics: the metrics of a done sample are on disk), and pending samples are still
/// untouched (NaN metrics, empty message).
[[maybe_unused]] void expect_rows_of(const fs::path& reference, const fs::path& partial) {
  SCOPED_TRACE("reference " + reference.string() + ", partial " + partial.string());
  const auto ref = read_datasets(reference), part = read_datasets(partial);
  ASSERT_TRUE(part.count("samples/status"));
  const RawDataset& st = part.at("samples/status");
  const size_t n = st.rows();
  std::vector<std::int64_t> status(n);
  std::memcpy(status.data(), st.bytes.data(), n * sizeof(std::int64_t));
  for (const auto& [name, dp] : part) {
    if (name.rfind("samples/", 0) != 0 && name.rfind("metrics/", 0) != 0) continue;
    ASSERT_TRUE(ref.count(name)) << name;
    const RawDataset& dr = ref.at(name);
    ASSERT_EQ(dr.dims, dp.dims) << name;
    ASSERT_EQ(dr.bytes.size(), dp.bytes.size()) << name;
    const size_t per_row = dp.row_bytes() / dp.element_size;
    const bool sampled = name == "samples/perturbation" || name == "samples/initial_error";
    int reported = 0;
    for (size_t i = 0; i < n && reported < 5; ++i) {
      const size_t first = i * per_row, last = first + per_row;
      if (sampled || (status[i] != -1 && name != kWallTimeDataset)) {
        const size_t k = first_difference(dr, dp, first, last);
        if (k != last) {
          ++reported;
          ADD_FAILURE() << "/" << name << " row " << i << " (status " << status[i]
                        << ") differs from the reference: " << element_text(dr, k) << " expected, "
                        << element_text(dp, k) << " found";
        }
      } else if (status[i] != -1) { // wall time of a done sample
        if (!std::isfinite(double_at(dp, i)))
          ++reported, ADD_FAILURE() << "/" << name << " row " << i << " not finite";
      } else if (name.rfind("metrics/", 0) == 0) {
        for (size_t k = first; k < last; ++k) {
          if (!std::isnan(double_at(dp, k))) {
            ++reported;
            ADD_FAILURE() << "/" << name << " row " << i << " is pending but has a value "
                          << element_text(dp, k);
            break;
          }
        }
      } else if (name == "samples/message") {
        const auto* row = dp.bytes.data() + i * dp.row_bytes();
        if (std::any_of(row, row + dp.row_bytes(), [](unsigned char c) { return c != 0; }))
          ++reported, ADD_FAILURE() << "pending sample " << i << " has a message";
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Fixture

class CampaignTest : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "." + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = shared_dir() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  Child start(const Args& args) { return bipedmc::start(args, dir_ / ("run" + std::to_string(++runs_))); }
  Outcome run(const Args& args) { return finish(start(args)); }

  /// A complete campaign `campaign STUDY --samples n --threads 2 EXTRA`, computed once per process.
  static fs::path reference(const std::string& study, long n, const Args& extra = {}) {
    static std::map<std::string, fs::path> cache;
    Args args{"campaign", study, "--samples", std::to_string(n), "--threads", "2", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string key = quoted(args);
    if (const auto it = cache.find(key); it != cache.end()) return it->second;
    const fs::path out = shared_dir() / ("reference_" + std::to_string(cache.size()) + ".h5");
    args.insert(args.end(), {"--out", out.string()});
    const Outcome o = finish(bipedmc::start(args, out.string()));
    if (o.exit_code != 0 && o.exit_code != 1) {
      ADD_FAILURE() << quoted(args) << " exited " << o.exit_code << "\n" << o.all();
      return out;
    }
    cache[key] = out;
    return out;
  }

  fs::path dir_;
  int runs_ = 0;
};

} // namespace
} // namespace bipedmc
