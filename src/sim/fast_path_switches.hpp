// Process-wide switches of simulate's fused path (sim/simulate.cpp), both on by default, for
// the benchmarks' baselines (tests/bench/bench_bipedmc.cpp) and the tests that compare the two
// sides.  Set them between simulations, not during them.
//
// * fused_batching: Radau IIA-5 is handed the batched fused right-hand side
//   (FusedClosedLoop::rhs_batch: the three stages of a Newton iteration and the Jacobian's
//   columns up to four states at a time; src/sim/fused_closed_loop.md, "6. Several states at
//   once"), or the fused right-hand side one state at a time.  The same bits either way in the
//   generic build (tests/test_fused_batch.cpp); in the x86-64-v3 build the scalar side is
//   contracted into fused multiply-adds and differs at rounding level.
// * fused_rows: the output rows are recorded with the fused evaluation (FusedRecorder,
//   sim/fused_recorder.hpp) or with the reference ClosedLoop::evaluate (BipedRecorder).  The two
//   differ in the last bits of the rows and metrics (to 1e-10 relative,
//   tests/test_fused_recorder.cpp), so a study's results are those of the default.
#pragma once

namespace bipedmc {

bool fused_batching();
void set_fused_batching(bool on);

bool fused_rows();
void set_fused_rows(bool on);

} // namespace bipedmc
