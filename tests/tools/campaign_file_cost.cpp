// The cost of the checksummed campaign file (issue #31, results/performance.md "Issue #31"):
// creates and fills an N-sample campaign file of studies/paper.toml in each format, in the same
// run, alternating (earliest, checksummed) R times: the file's creation (allocation, fill and
// every sample's perturbation, as `campaign` does before its first block), the commit of every
// sample block by block (CampaignFile::write_samples, metrics flushed before statuses, the
// study's block), and a full read of it (scan_hdf5_file, what `verify` reads).  The samples'
// metrics are synthetic (no simulation): the store's time alone, the same in both formats.
//
// Usage: bipedmc_campaign_file_cost [N = 1000000] [R = 3] [DIR = .]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "campaign/campaign_file.hpp"
#include "io/hdf5_scan.hpp"
#include "io/study_file.hpp"

using namespace bipedmc;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::stol(argv[1]) : 1000000;
  const int reps = argc > 2 ? std::stoi(argv[2]) : 3;
  const std::filesystem::path dir = argc > 3 ? argv[3] : ".";
  const CampaignStudy study = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/paper.toml");
  const Sampler sampler(study.campaign.design, study.uncertainty, n, study.campaign.seed);
  const CampaignIdentity id{study_hash(study.source_text), study.campaign.seed,
                            to_string(study.campaign.design), n};
  const long block = study.campaign.block;
  std::vector<SampleMetrics> rows(static_cast<size_t>(block));
  std::vector<std::string> messages(static_cast<size_t>(block));
  std::printf("N = %ld samples, block %ld, %d repetitions\n", n, block, reps);
  std::printf("%-12s %10s %10s %10s %10s %14s\n", "format", "create_s", "write_s", "total_s", "read_s",
              "bytes");
  for (int r = 0; r < reps; ++r) {
    for (const H5Format format : {H5Format::kEarliest, H5Format::kChecksummed}) {
      set_created_format(format);
      const std::string path = (dir / "campaign_file_cost.h5").string();
      std::filesystem::remove(path);
      const auto t0 = std::chrono::steady_clock::now();
      double create_s = 0;
      {
        CampaignFile f = CampaignFile::create(path, study, sampler, id, "", true);
        create_s = seconds_since(t0);
        for (long first = 0; first < n; first += block) {
          const long count = std::min(block, n - first);
          rows.resize(static_cast<size_t>(count));
          messages.resize(static_cast<size_t>(count));
          for (long k = 0; k < count; ++k)
            for (int v = 0; v < kNumMetricValues; ++v)
              rows[static_cast<size_t>(k)].values[static_cast<size_t>(v)] =
                  1.0 + 1e-3 * v + 1e-9 * (first + k);
          f.write_samples(first, rows, messages);
        }
        f.set_complete(true);
      }
      const double total_s = seconds_since(t0);
      const auto t1 = std::chrono::steady_clock::now();
      const H5Scan scan = scan_hdf5_file(H5File::open(path));
      const double read_s = seconds_since(t1);
      std::printf("%-12s %10.2f %10.2f %10.2f %10.2f %14ju%s\n",
                  format == H5Format::kEarliest ? "earliest" : "checksummed", create_s, total_s - create_s,
                  total_s, read_s, static_cast<std::uintmax_t>(std::filesystem::file_size(path)),
                  scan.findings.empty() ? "" : "  (findings!)");
      std::fflush(stdout);
      std::filesystem::remove(path);
    }
  }
  return 0;
}
