#include "campaign/mpi_campaign.hpp"

#ifdef BIPEDMC_WITH_MPI

#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "campaign/campaign_block.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/progress.hpp"
#include "exec/build_info.hpp"
#include "exec/exit_status.hpp"
#include "exec/thread_count.hpp"

namespace bipedmc {

namespace {

enum Tag : int { kTagRequest = 1, kTagAssign = 2, kTagResult = 3, kTagDone = 4 };

/// Every rank's instruction set (exec/build_info.hpp) on rank 0, empty elsewhere (collective).  One
/// mpirun may start different binaries (MPMD, "mpirun -n 1 a : -n 1 b"), and the samples of
/// the one file must come from builds of one instruction set.
std::vector<std::string> gather_isas(int rank, int size) {
  constexpr int kWidth = 32;
  char mine[kWidth] = {};
  std::strncpy(mine, kBuildIsa, kWidth - 1);
  std::vector<char> all(rank == 0 ? static_cast<size_t>(kWidth) * static_cast<size_t>(size) : 0);
  MPI_Gather(mine, kWidth, MPI_CHAR, all.data(), kWidth, MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::string> isas;
  for (size_t k = 0; k < all.size(); k += kWidth)
    isas.emplace_back(&all[k]);
  return isas;
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

bool g_initialised_here = false;

// ---- messages ---------------------------------------------------------------------------
// Assign: int64 block (-1: no more work) followed by the block's pending mask.
// Result: int64 first, int64 size, then per entry: computed (1 byte), status (int64),
//         the metric values (doubles), the message (kMessageWidth bytes, zero padded).

template <class T> void put(std::vector<char>& buf, const T& v) {
  const char* p = reinterpret_cast<const char*>(&v);
  buf.insert(buf.end(), p, p + sizeof(T));
}
template <class T> T get(const char*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

std::vector<char> pack_assign(long block, const std::vector<char>& mask) {
  std::vector<char> buf;
  put<std::int64_t>(buf, block);
  buf.insert(buf.end(), mask.begin(), mask.end());
  return buf;
}

std::vector<char> pack_result(const BlockResult& r) {
  std::vector<char> buf;
  put<std::int64_t>(buf, r.first);
  put<std::int64_t>(buf, static_cast<std::int64_t>(r.computed.size()));
  for (size_t k = 0; k < r.computed.size(); ++k) {
    buf.push_back(r.computed[k]);
    put<std::int64_t>(buf, static_cast<std::int64_t>(r.rows[k].status));
    for (double v : r.rows[k].values)
      put(buf, v);
    std::string m = r.messages[k].substr(0, kMessageWidth);
    m.resize(kMessageWidth, '\0');
    buf.insert(buf.end(), m.begin(), m.end());
  }
  return buf;
}

BlockResult unpack_result(const std::vector<char>& buf) {
  BlockResult r;
  const char* p = buf.data();
  r.first = static_cast<long>(get<std::int64_t>(p));
  const auto n = static_cast<size_t>(get<std::int64_t>(p));
  r.computed.resize(n);
  r.rows.resize(n);
  r.messages.resize(n);
  for (size_t k = 0; k < n; ++k) {
    r.computed[k] = *p++;
    r.rows[k].status = static_cast<SimStatus>(get<std::int64_t>(p));
    for (double& v : r.rows[k].values)
      v = get<double>(p);
    r.messages[k].assign(p, std::find(p, p + kMessageWidth, '\0'));
    p += kMessageWidth;
  }
  return r;
}

std::vector<char> receive(int source, int tag, MPI_Status& status) {
  MPI_Probe(source, tag, MPI_COMM_WORLD, &status);
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  std::vector<char> buf(static_cast<size_t>(count));
  MPI_Recv(buf.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return buf;
}

void send(const std::vector<char>& buf, int dest, int tag) {
  MPI_Send(buf.data(), static_cast<int>(buf.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

/// Rank 0: the file, the queue of blocks, and the service of the workers' messages.
class Coordinator {
public:
  Coordinator(const CampaignStudy& study, CampaignRun& run, bool progress, int workers)
      : study_(study), run_(run), queue_(run.blocks().begin(), run.blocks().end()),
        progress_(run.todo(), progress), workers_(workers) {}

  CampaignSummary run() {
    while (true) {
      serve(false);
      if (stop_requested() || queue_.empty()) break;
      const long b = queue_.front();
      queue_.pop_front();
      const BlockResult r = compute_block(study_, run_.sampler(), b * run_.block_size(), run_.pending(b),
                                          run_.threads(), [this](long finished, long failed) {
                                            serve(false);
                                            progress_.update(computed_ + finished, failed_ + failed);
                                          });
      commit(r);
    }
    while (done_ < workers_)
      serve(true); // drain: every worker reports DONE after its last result
    progress_.finish(computed_, failed_);
    return run_.finish(g_stop_signal.load());
  }

private:
  /// Handles the messages waiting (all of them; with `block`, waits for at least one).
  void serve(bool block) {
    while (true) {
      int flag = 0;
      MPI_Status st;
      if (block) {
        MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
        flag = 1;
        block = false;
      } else {
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      }
      if (!flag) return;
      const std::vector<char> buf = receive(st.MPI_SOURCE, st.MPI_TAG, st);
      if (st.MPI_TAG == kTagRequest) {
        long b = -1;
        if (!stop_requested() && !queue_.empty()) {
          b = queue_.front();
          queue_.pop_front();
        }
        send(pack_assign(b, b >= 0 ? run_.pending(b) : std::vector<char>{}), st.MPI_SOURCE, kTagAssign);
      } else if (st.MPI_TAG == kTagResult) {
        commit(unpack_result(buf));
      } else if (st.MPI_TAG == kTagDone) {
        ++done_;
      }
    }
  }

  void commit(const BlockResult& r) {
    run_.commit(r);
    computed_ += r.count();
    failed_ += r.failed();
    progress_.update(computed_, failed_);
  }

  const CampaignStudy& study_;
  CampaignRun& run_;
  std::deque<long> queue_;
  Progress progress_;
  int workers_;
  int done_ = 0;
  long computed_ = 0, failed_ = 0;
};

/// Other ranks: request blocks (two in flight, so the next one is already there when a
/// block ends), compute them, send the rows.
void work(const CampaignStudy& study, const CampaignOptions& options, long n) {
  const std::uint64_t seed = options.seed_given ? options.seed : study.campaign.seed;
  const Sampler sampler(study.campaign.design, study.uncertainty, n, seed);
  const int threads = thread_count(options.threads, study.campaign.threads);
  const long block = study.campaign.block;
  int outstanding = 0;
  const std::vector<char> empty;
  for (int j = 0; j < 2; ++j, ++outstanding)
    send(empty, 0, kTagRequest);
  while (outstanding > 0) {
    MPI_Status st;
    const std::vector<char> buf = receive(0, kTagAssign, st);
    --outstanding;
    const char* p = buf.data();
    const long b = static_cast<long>(get<std::int64_t>(p));
    if (b < 0 || stop_requested()) continue;
    const std::vector<char> mask(p, buf.data() + buf.size());
    send(pack_result(compute_block(study, sampler, b * block, mask, threads)), 0, kTagResult);
    if (!stop_requested()) {
      send(empty, 0, kTagRequest);
      ++outstanding;
    }
  }
  send(empty, 0, kTagDone);
}

} // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_initialised_here = true;
}

MpiSession::~MpiSession() {
  if (g_initialised_here) MPI_Finalize();
}

bool MpiSession::active() {
  return g_initialised_here;
}

int MpiSession::rank() {
  int r = 0;
  if (active()) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int MpiSession::size() {
  int s = 1;
  if (active()) MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

CampaignSummary run_campaign_mpi(const CampaignStudy& study, const CampaignOptions& options) {
  const int rank = MpiSession::rank(), size = MpiSession::size();
  StopSignalGuard signals;
  const long n = campaign_samples(study, options);
  const std::vector<std::string> isas = gather_isas(rank, size);
  if (rank == 0) {
    std::unique_ptr<CampaignRun> run;
    int code = 0;
    try {
      for (int r = 1; r < size; ++r)
        if (isas[static_cast<size_t>(r)] != kBuildIsa)
          throw CampaignRefused(
              "rank " + std::to_string(r) + " runs a bipedmc built for another instruction set (isa: " +
              isas[static_cast<size_t>(r)] + " on rank " + std::to_string(r) + ", " + kBuildIsa +
              " on rank 0): the samples of one campaign file must come from builds of one "
              "instruction set");
      run = std::make_unique<CampaignRun>(study, options);
    } catch (...) {
      // Every rank exits with the status rank 0 reports for the same exception.
      code = exit_status(std::current_exception());
      MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
      throw;
    }
    MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
    try {
      return Coordinator(study, *run, options.progress, size - 1).run();
    } catch (const std::exception& e) {
      // The workers wait for rank 0: end the whole job rather than leave them hanging.
      // What was written is on disk and --resume completes it.
      std::fprintf(stderr, "bipedmc: rank 0: %s; aborting the MPI job\n", e.what());
      MPI_Abort(MPI_COMM_WORLD, 3);
      throw;
    }
  }
  int code = 0;
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (code != 0) throw MpiWorkerAbort(code);
  work(study, options, n);
  CampaignSummary s;
  s.samples = n;
  return s;
}

int mpi_agree_exit_code(int code) {
  if (!MpiSession::active()) return code;
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return code;
}

} // namespace bipedmc

#else // no MPI: a session that is never active

namespace bipedmc {
MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
bool MpiSession::active() {
  return false;
}
int MpiSession::rank() {
  return 0;
}
int MpiSession::size() {
  return 1;
}
CampaignSummary run_campaign_mpi(const CampaignStudy& study, const CampaignOptions& options) {
  return run_campaign(study, options);
}
int mpi_agree_exit_code(int code) {
  return code;
}
} // namespace bipedmc

#endif
