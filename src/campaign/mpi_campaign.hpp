// Campaigns across MPI ranks (src/campaign/README.md, "MPI").  Built when CMake finds MPI
// (BIPEDMC_WITH_MPI); the single-process driver does not depend on it.
#pragma once

#include <stdexcept>

#include "campaign/campaign_runner.hpp"

namespace bipedmc {

/// MPI for the lifetime of the process, initialised only when the process was started by
/// an MPI launcher (mpirun / srun), so that plain runs never touch MPI.
class MpiSession {
public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  static bool active();
  static int rank();
  static int size();
};

/// Thrown on a worker rank when rank 0 could not start the campaign; carries rank 0's exit status.
class MpiWorkerAbort : public std::runtime_error {
public:
  explicit MpiWorkerAbort(int code) : std::runtime_error("rank 0 refused the campaign"), code_(code) {}
  int code() const { return code_; }

private:
  int code_;
};

/// The campaign on every rank of MPI_COMM_WORLD.  Rank 0 owns the file (serial HDF5, one
/// writer), hands out blocks on request (dynamic balancing), computes blocks itself between
/// requests, and writes every result as it arrives; the other ranks compute blocks with
/// OpenMP and send their rows.  The file equals a single-process run bit for bit (every
/// dataset but /metrics/wall_time).  Returns the summary on rank 0; on the other ranks a
/// summary with only `samples` set.  Exceptions of rank 0 (refusals) are rethrown there and
/// become MpiWorkerAbort elsewhere.
CampaignSummary run_campaign_mpi(const CampaignStudy& study, const CampaignOptions& options);

/// Rank 0's exit status, known to every rank (collective).
int mpi_agree_exit_code(int code);

} // namespace bipedmc
