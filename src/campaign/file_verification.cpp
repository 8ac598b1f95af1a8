#include "campaign/file_verification.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>

#include "base/errors.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "campaign/worst_case_search.hpp"
#include "io/study_file.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

namespace {

/// At most this many findings of one kind are listed (the rest counted).
constexpr long kMaxListed = 10;

struct Verifier {
  FileVerification& v;
  const H5Group& root;

  void find(const std::string& what) { v.findings.push_back(what); }

  /// Runs one check; an exception (an object missing, of another type) is a finding.
  template <class F> void check(const std::string& object, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      find(object + ": " + e.what());
    }
  }

  /// A counted finding: the first kMaxListed cases are listed.
  struct Counter {
    Verifier& owner;
    std::string object;
    long count = 0;
    void add(const std::string& what) {
      if (++count <= kMaxListed) owner.find(object + ": " + what);
    }
    ~Counter() {
      if (count > kMaxListed)
        owner.find(object + ": " + std::to_string(count - kMaxListed) + " more cases like the above");
    }
  };

  static bool inside(const std::array<double, kNumSampled>& bounds, const double* x) {
    for (int c = 0; c < kNumSampled; ++c) {
      const double b = bounds[static_cast<size_t>(c)];
      if (!(std::abs(x[c]) <= b * (1.0 + 1e-9) + 1e-300)) return false;
    }
    return true;
  }

  void provenance() {
    check("/", [&] {
      if (!root.has_attribute("tool") || root.read_string_attribute("tool") != "bipedmc")
        find("/@tool: not \"bipedmc\": not a file of bipedmc");
      if (!root.has_attribute("version") || root.read_string_attribute("version").empty())
        find("/@version: the build that wrote the file is not recorded");
      if (!root.has_attribute("isa"))
        v.notes.push_back("the instruction set is not recorded (a file written before it was): generic");
      else if (root.read_string_attribute("isa").empty())
        find("/@isa: empty");
    });
  }

  /// The stored study: parses, and matches study_hash when the file stores one.
  std::optional<CampaignStudy> study() {
    if (!root.has_attribute("study_text")) return std::nullopt;
    std::optional<CampaignStudy> out;
    check("/@study_text", [&] {
      const std::string text = root.read_string_attribute("study_text");
      if (root.has_attribute("study_hash")) {
        const std::string stored = root.read_string_attribute("study_hash");
        if (stored != study_hash(text))
          find("/@study_text: its hash is " + study_hash(text) + ", the file stores " + stored +
               " (/@study_hash): the study text or the hash is damaged");
      }
      const std::string name =
          root.has_attribute("study_path") ? root.read_string_attribute("study_path") : "";
      try {
        out = parse_study(text, name);
      } catch (const std::exception& e) {
        find(std::string("/@study_text: does not parse: ") + e.what());
      }
    });
    return out;
  }

  void campaign(const std::optional<CampaignStudy>& study) {
    long n = -1;
    check("/@samples", [&] {
      n = static_cast<long>(root.read_int_attribute("samples"));
      if (n <= 0) {
        find("/@samples: " + std::to_string(n) + " is not a number of samples");
        n = -1;
      }
    });
    if (n < 0) return;
    const auto rows_ok = [&](const std::string& name, long cols, H5T_class_t type = H5T_FLOAT) {
      if (!root.contains(name)) {
        find("/" + name + ": missing");
        return false;
      }
      const H5Dataset d = root.open_dataset(name);
      const H5Id t(H5Dget_type(d.id()), H5Tclose);
      const H5T_class_t have = t.valid() ? H5Tget_class(t.get()) : H5T_NO_CLASS;
      if (have != type) {
        const auto type_name = [](H5T_class_t c) {
          return c == H5T_FLOAT     ? "floating point"
                 : c == H5T_INTEGER ? "integer"
                 : c == H5T_STRING  ? "string"
                                    : "other";
        };
        find("/" + name + ": of " + type_name(have) + " elements, not " + type_name(type));
        return false;
      }
      const std::vector<hsize_t> shape = d.shape();
      const bool ok =
          !shape.empty() && static_cast<long>(shape[0]) == n &&
          (cols == 0 ? shape.size() == 1 : shape.size() == 2 && static_cast<long>(shape[1]) == cols);
      if (!ok) {
        std::string dims;
        for (hsize_t d : shape)
          dims += (dims.empty() ? "" : " x ") + std::to_string(d);
        find("/" + name + ": shape " + (dims.empty() ? std::string("scalar") : dims) + ", not " +
             std::to_string(n) + (cols == 0 ? std::string() : " x " + std::to_string(cols)) +
             " (/@samples = " + std::to_string(n) + ")");
      }
      return ok;
    };
    bool shapes = true;
    check("/samples", [&] {
      shapes &= rows_ok("samples/perturbation", kNumSampledParams);
      shapes &= rows_ok("samples/initial_error", kNumSampled - kNumSampledParams);
      shapes &= rows_ok("samples/status", 0, H5T_INTEGER);
      shapes &= rows_ok("samples/message", 0, H5T_STRING);
    });
    std::vector<const MetricInfo*> metrics;
    for (const MetricInfo& m : kMetrics) {
      const std::string name = std::string("metrics/") + m.name;
      check("/" + name, [&] {
        // A metric the file's layout names must be there; one it does not (an older file) is
        // said missing by report.
        if (!root.contains(name)) {
          const std::string layout =
              root.has_attribute("metrics") ? root.read_string_attribute("metrics") : "";
          const std::string entry =
              m.name + (m.cols > 1 ? "[" + std::to_string(m.cols) + "]" : std::string());
          if (("," + layout + ",").find("," + entry + ",") != std::string::npos)
            find("/" + name + ": missing");
          return;
        }
        if (rows_ok(name, m.cols == 1 ? 0 : m.cols)) metrics.push_back(&m);
      });
    }
    check("/samples/status@codes", [&] {
      const std::vector<std::string> codes =
          root.open_dataset("samples/status").read_strings_attribute("codes");
      for (size_t c = 0; c < codes.size() && c < static_cast<size_t>(kNumSimStatus); ++c)
        if (codes[c] != to_string(static_cast<SimStatus>(c)))
          find("/samples/status@codes: code " + std::to_string(c) + " is \"" + codes[c] + "\", not \"" +
               to_string(static_cast<SimStatus>(c)) + "\"");
      if (codes.size() > static_cast<size_t>(kNumSimStatus))
        find("/samples/status@codes: " + std::to_string(codes.size()) + " codes, this version knows " +
             std::to_string(kNumSimStatus));
    });
    if (!shapes) return;
    const std::array<double, kNumSampled> bounds =
        study ? sampled_bounds(study->uncertainty) : std::array<double, kNumSampled>{};
    long pending = 0, closed_loop_failures = 0;
    check("/samples", [&] {
      const CampaignFile f = CampaignFile::open_read(v.path);
      Counter bad_code{*this, "/samples/status"}, pattern{*this, "/samples/status"},
          outside{*this, "/samples/perturbation, /samples/initial_error"};
      const H5Dataset status_set = root.open_dataset("samples/status");
      const long block = 8192;
      for (long first = 0; first < n; first += block) {
        const long count = std::min(block, n - first);
        std::vector<std::int64_t> status(static_cast<size_t>(count));
        status_set.read_rows(static_cast<hsize_t>(first), status.data(), static_cast<hsize_t>(count), 1);
        const std::vector<std::string> messages = f.read_messages(first, count);
        std::vector<std::vector<double>> values;
        for (const MetricInfo* m : metrics)
          values.push_back(f.read_metric(*m, first, count));
        const std::vector<double> points = f.read_perturbations(first, count);
        for (long r = 0; r < count; ++r) {
          const long i = first + r;
          const std::int64_t code = status[static_cast<size_t>(r)];
          const std::string sample = "sample " + std::to_string(i) + ": ";
          if (code < kStatusPending || code >= kNumSimStatus) {
            bad_code.add("code " + std::to_string(code) + " of sample " + std::to_string(i) +
                         " is neither -1 (pending) nor one of the " + std::to_string(kNumSimStatus) +
                         " codes");
            continue;
          }
          if (study && !inside(bounds, &points[static_cast<size_t>(r * kNumSampled)]))
            outside.add(sample + "outside the study's uncertainty box");
          const bool has_message = !messages[static_cast<size_t>(r)].empty();
          std::string wrong;
          if (code == kStatusPending) {
            // Nothing to check: a write stopped between a row's metrics and its status (the
            // commit order, campaign_file.hpp) leaves values and a message in a pending row.
            ++pending;
          } else if (code == static_cast<std::int64_t>(SimStatus::kOk)) {
            if (has_message) wrong = "ok with a failure message";
            for (size_t k = 0; k < metrics.size() && wrong.empty(); ++k) {
              const bool failure_time = metrics[k] == &kMetrics[kFailureTime];
              for (int c = 0; c < metrics[k]->cols && wrong.empty(); ++c)
                if (std::isnan(values[k][static_cast<size_t>(r * metrics[k]->cols + c)]) != failure_time)
                  wrong = std::string("ok with ") + (failure_time ? "a failure time" : "no value of ") +
                          (failure_time ? "" : metrics[k]->name);
            }
          } else {
            closed_loop_failures += is_closed_loop_failure(static_cast<SimStatus>(code)) ? 1 : 0;
            if (!has_message)
              wrong = std::string(to_string(static_cast<SimStatus>(code))) + " without a failure message";
          }
          if (!wrong.empty()) pattern.add(sample + wrong);
        }
      }
    });
    check("/@complete", [&] {
      const std::int64_t complete = root.read_int_attribute("complete");
      // complete 0 with nothing pending: a run stopped after its last sample, before it said so.
      if (complete != 0 && (complete != 1 || pending > 0))
        find("/@complete: " + std::to_string(complete) + " with " + std::to_string(pending) +
             " pending samples");
    });
    if (root.contains("worst_case")) worst_case(n, study, bounds, pending == 0 ? closed_loop_failures : -1);
  }

  void points_inside(const H5Group& g, const std::string& name, const std::array<double, kNumSampled>& bounds,
                     long rows) {
    const H5Array<double> p = g.read_doubles(name);
    if (p.rows() != static_cast<size_t>(rows) || p.cols() != static_cast<size_t>(kNumSampled) ||
        p.shape.size() != 2) {
      find(g.path() + "/" + name + ": " + std::to_string(p.rows()) + " x " + std::to_string(p.cols()) +
           ", not " + std::to_string(rows) + " x " + std::to_string(kNumSampled));
      return;
    }
    Counter outside{*this, g.path() + "/" + name};
    for (long r = 0; r < rows; ++r)
      if (!inside(bounds, &p.values[static_cast<size_t>(r) * kNumSampled]))
        outside.add("row " + std::to_string(r) + " is outside the study's uncertainty box");
  }

  /// A tune file (src/tune/README.md, "File"): /metrics/status holds G x M codes, each pending
  /// (-1) or one of the codes; /metrics/requirements_met each -1, 0 or 1; every other /metrics
  /// dataset has the G x M leading shape of /metrics/status.
  void tune() {
    check("/metrics", [&] {
      const H5Group g = root.open_group("metrics");
      const H5Dataset status = g.open_dataset("status");
      const std::vector<hsize_t> shape = status.shape();
      if (shape.size() != 2) {
        find("/metrics/status: " + std::to_string(shape.size()) + " dimensions, not 2 (gain set, sample)");
        return;
      }
      const auto in_range = [&](const std::string& name, std::int64_t lo, std::int64_t hi) {
        const H5Array<std::int64_t> a = g.read_ints(name);
        Counter bad{*this, "/metrics/" + name};
        for (size_t r = 0; r < a.values.size(); ++r)
          if (a.values[r] < lo || a.values[r] > hi)
            bad.add("value " + std::to_string(r) + " is " + std::to_string(a.values[r]) + ", not in [" +
                    std::to_string(lo) + ", " + std::to_string(hi) + "]");
      };
      in_range("status", -1, kNumSimStatus - 1);
      if (g.contains("requirements_met")) in_range("requirements_met", -1, 1);
      std::vector<std::string> names;
      const auto collect = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      };
      H5Literate(g.id(), H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, collect, &names);
      for (const std::string& name : names)
        check("/metrics/" + name, [&] {
          const std::vector<hsize_t> d = g.open_dataset(name).shape();
          if (d.size() < 2 || d[0] != shape[0] || d[1] != shape[1])
            find("/metrics/" + name + ": its leading shape is not the " + std::to_string(shape[0]) + " x " +
                 std::to_string(shape[1]) + " (gain set, sample) of /metrics/status");
        });
    });
  }

  void codes_in_range(const H5Group& g, const std::string& name, long rows) {
    const H5Array<std::int64_t> s = g.read_ints(name);
    if (s.values.size() != static_cast<size_t>(rows))
      find(g.path() + "/" + name + ": " + std::to_string(s.values.size()) + " values, not " +
           std::to_string(rows));
    Counter bad{*this, g.path() + "/" + name};
    for (size_t r = 0; r < s.values.size(); ++r)
      if (s.values[r] < 0 || s.values[r] >= kNumSimStatus)
        bad.add("row " + std::to_string(r) + ": code " + std::to_string(s.values[r]) + " is not one of the " +
                std::to_string(kNumSimStatus) + " codes");
  }

  void worst_case(long n, const std::optional<CampaignStudy>& study,
                  const std::array<double, kNumSampled>& bounds, long closed_loop_failures) {
    long corners = 0;
    check("/worst_case/corners", [&] {
      const H5Group wc = root.open_group("worst_case");
      if (!wc.contains("corners")) return;
      const H5Group g = wc.open_group("corners");
      corners = static_cast<long>(g.read_strings_attribute("labels").size());
      if (study) points_inside(g, "points", bounds, corners);
      if (g.contains("status")) codes_in_range(g, "status", corners);
    });
    check("/worst_case", [&] {
      const H5Group wc = root.open_group("worst_case");
      for (const std::string& name : wc.read_strings_attribute("objectives")) {
        check("/worst_case/" + name, [&] {
          const H5Group g = wc.open_group(name);
          const std::string where = g.path();
          if (g.has_attribute("sampled_failures") && closed_loop_failures >= 0 &&
              g.read_int_attribute("sampled_failures") != closed_loop_failures)
            find(where + "@sampled_failures: " + std::to_string(g.read_int_attribute("sampled_failures")) +
                 ", /samples/status has " + std::to_string(closed_loop_failures) + " closed-loop failures");
          if (g.has_attribute("corner_best")) {
            const std::int64_t c = g.read_int_attribute("corner_best");
            if (c < 0 || c >= std::max<long>(corners, 1))
              find(where + "@corner_best: " + std::to_string(c) + " is not a corner (0.." +
                   std::to_string(corners - 1) + ")");
          }
          const std::int64_t runs = g.read_int_attribute("runs");
          if (runs < 0 || runs > n + corners) {
            find(where + "@runs: " + std::to_string(runs) + " is not a number of runs");
            return;
          }
          if (runs == 0) return;
          const std::vector<std::int64_t> start = g.read_ints("start_sample").values;
          if (start.size() != static_cast<size_t>(runs))
            find(where + "/start_sample: " + std::to_string(start.size()) + " values, @runs is " +
                 std::to_string(runs));
          Counter bad{*this, where + "/start_sample"};
          for (size_t r = 0; r < start.size(); ++r)
            if (start[r] < -1 || start[r] >= n)
              bad.add("run " + std::to_string(r) + ": sample " + std::to_string(start[r]) +
                      " is not one of the " + std::to_string(n));
          if (g.contains("start_corner")) {
            const std::vector<std::int64_t> corner = g.read_ints("start_corner").values;
            Counter badc{*this, where + "/start_corner"};
            for (size_t r = 0; r < corner.size(); ++r)
              if (corner[r] < -1 || corner[r] >= corners)
                badc.add("run " + std::to_string(r) + ": corner " + std::to_string(corner[r]) +
                         " is not one of the " + std::to_string(corners));
          }
          if (study) points_inside(g, "best_point", bounds, runs);
          if (g.contains("best_status")) codes_in_range(g, "best_status", runs);
          if (g.contains("start_status")) codes_in_range(g, "start_status", runs);
        });
      }
    });
  }
};

} // namespace

FileVerification verify_file(const std::string& path) {
  FileVerification v;
  v.path = path;
  H5File file = [&] {
    try {
      return H5File::open(path);
    } catch (const std::exception& e) {
      throw InputError(path + " cannot be read: " + e.what());
    }
  }();
  try {
    v.scan = scan_hdf5_file(file);
  } catch (const std::exception& e) {
    throw InputError(path + " cannot be read: " + e.what());
  }
  for (const std::string& f : v.scan.findings)
    v.findings.push_back(f);
  if (!v.scan.checksummed)
    v.notes.push_back(
        "the file is of the earliest HDF5 format (written before bipedmc checksummed its files): "
        "it cannot be checked for damage, only for consistency");
  else if (v.scan.unchecked_datasets > 0)
    v.notes.push_back(std::to_string(v.scan.unchecked_datasets) + " dataset(s) carry no checksum");
  // Attributes of a damaged global heap are not read again: HDF5 1.10.8 can crash on them.
  if (v.scan.heap_damaged) return v;
  const H5Group root = file.root();
  Verifier check{v, root};
  check.check("/@kind", [&] {
    if (root.has_attribute("kind")) v.kind = root.read_string_attribute("kind");
  });
  check.provenance();
  const std::optional<CampaignStudy> study = check.study();
  if (v.kind == "campaign") check.campaign(study);
  if (v.kind == "tune") check.tune();
  return v;
}

void require_sound_file(const std::string& path) {
  if (!std::filesystem::exists(path)) return; // the caller's open says it is missing
  {
    // A file that is not HDF5 at all is left to the caller's open, which names what it expected.
    const htri_t hdf5 = H5Fis_hdf5(path.c_str());
    H5Eclear2(H5E_DEFAULT);
    if (hdf5 <= 0) return;
  }
  const FileVerification v = verify_file(path);
  if (v.sound()) return;
  throw InputError(path + " is damaged (bipedmc verify " + path + ": " + std::to_string(v.findings.size()) +
                   " finding" + (v.findings.size() == 1 ? "" : "s") + "): " + v.findings.front());
}

} // namespace bipedmc
