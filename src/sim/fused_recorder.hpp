// The output rows of the fused path (issue #13): BipedRecorder's row (sim/biped_recorder.hpp)
// from the quantities the fused right-hand side computes anyway (FusedClosedLoop::fused_point)
// instead of the reference ClosedLoop::evaluate with its two full reduced models.  The maths is
// in src/sim/fused_closed_loop.md, "7. The output rows"; tests/test_fused_recorder.cpp checks
// every value against the reference recorder.
#pragma once

#include "sim/biped_recorder.hpp"
#include "sim/fused_closed_loop.hpp"

namespace bipedmc {

/// observer(x, t, row) for ode::integrate_on_grid: the row of the fused evaluation, stored by
/// the reference recorder (BipedRecorder::store); where the fused path does not decide -- a
/// state fused_point rejects, a non-finite value -- the reference recorder evaluates the row
/// itself, with its statuses and messages.  Holds references only.  Under sampled-data
/// control (`ws` given, its hold set: the workspace of the reference recorder and of the loop)
/// the row is that of FusedClosedLoop::fused_point_held: the law at the true state with the
/// held integral of e, the plant under the actuators' output and the joint friction.
class FusedRecorder {
public:
  FusedRecorder(const FusedClosedLoop& fused, BipedRecorder& reference, const LoopWorkspace* ws = nullptr)
      : fused_(fused), reference_(reference), ws_(ws) {}

  void operator()(const State& x, double t, int row);

  /// The row's values at (x, t) by the fused path: false (v unspecified) where the reference
  /// must decide.
  bool fused_row(const State& x, double t, RowValues& v) const;

private:
  const FusedClosedLoop& fused_;
  BipedRecorder& reference_;
  const LoopWorkspace* ws_;
};

} // namespace bipedmc
