// The process-wide choice whether simulate hands Radau IIA-5 the batched fused right-hand side
// (FusedClosedLoop::rhs_batch: the three stages of a Newton iteration and the Jacobian's
// columns up to four states at a time; src/sim/fused_closed_loop.md, "6. Several states at
// once") or
// the fused right-hand side one state at a time.  On by default.  The samples are the same
// bits either way (tests/test_fused_batch.cpp); the switch exists for the benchmarks' baseline
// (tests/bench/bench_bipedmc.cpp, BM_SampleDefaultScalar) and for that test.  Set it between
// simulations, not during them.  A BIPEDMC_ISA = x86-64-v3 build never batches (simulate.cpp).
#pragma once

namespace bipedmc {

bool fused_batching();
void set_fused_batching(bool on);

} // namespace bipedmc
