// How large a campaign file will be, and whether it fits where it is to be written.
//
// A campaign file has every dataset at its final shape from the start (campaign_file.hpp), so
// its size is known before it is created: a fixed part (attributes, study groups, dataset
// headers) plus, per sample, one row of every per-sample dataset
//   26 x 8 B perturbation + initial error, 8 B status, kMessageWidth B message,
//   8 B per metric column (kMetrics).
// `--samples 1099511627776` would need about 1.7 PB; without this check the file grew until
// the disk was full (issue #11).
#pragma once

#include <csignal>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "base/errors.hpp"

namespace bipedmc {

/// Bytes of one sample's rows over all per-sample datasets of a campaign file with
/// `factor_columns` implementation factor columns (the varied factors of the study).
std::uint64_t campaign_bytes_per_sample(int factor_columns = 0);
/// Upper estimate of the size of a campaign file of `samples` samples [bytes]; saturates at
/// UINT64_MAX instead of overflowing.
std::uint64_t estimate_campaign_bytes(long samples, int factor_columns = 0);
/// Bytes available to an unprivileged writer in the directory that would hold `path`
/// (statvfs f_bavail x f_frsize); nullopt when it cannot be asked.
std::optional<std::uint64_t> free_bytes_beside(const std::string& path);
/// "1.7 PB", "213 kB": a byte count for messages (decimal units, 3 significant digits).
std::string format_bytes(std::uint64_t bytes);

/// Refuses (CampaignTooLarge, exit 2, nothing written) a campaign file that cannot fit beside
/// `path`: names the samples, the estimated size and the free space.
class CampaignTooLarge : public RefusalError {
public:
  using RefusalError::RefusalError;
};
void check_campaign_fits(const std::string& path, long samples, int factor_columns = 0);

/// A stop signal (SIGINT, SIGTERM) arrived while a campaign file was being created; the
/// partial file has been removed.  Ends the command with 128 + signal.
class CampaignCreationInterrupted : public std::runtime_error {
public:
  CampaignCreationInterrupted(const std::string& path, int signal)
      : std::runtime_error("interrupted by signal " + std::to_string(signal) + " while creating " + path +
                           "; nothing was written"),
        signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

} // namespace bipedmc
