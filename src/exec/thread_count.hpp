// The thread count of a run: the command line's, else the study's, else every core.
#pragma once

namespace bipedmc {

/// `requested` (--threads) when > 0, else `configured` (the study's campaign.threads) when
/// > 0, else omp_get_max_threads().  Every parallel driver resolves its 0 = "all cores" here.
int thread_count(int requested, int configured = 0);

} // namespace bipedmc
