// The process-wide choice whether simulate's fused path records its output rows with the fused
// evaluation (FusedRecorder, sim/fused_recorder.hpp) or with the reference ClosedLoop::evaluate
// (BipedRecorder).  On by default.  Unlike the batching switch (sim/fused_batching.hpp) the two
// differ in the last bits of the rows and metrics (to 1e-10 relative, tests/test_fused_recorder.cpp),
// so a study's results are those of the default; the switch exists for the benchmarks'
// baseline (tests/bench/bench_bipedmc.cpp) and for that test.  Set it between simulations, not
// during them.
#pragma once

namespace bipedmc {

bool fused_rows();
void set_fused_rows(bool on);

} // namespace bipedmc
