#include "sim/fast_path_switches.hpp"

#include <atomic>

namespace bipedmc {

namespace {
std::atomic<bool> batching{true};
std::atomic<bool> rows{true};
} // namespace

bool fused_batching() {
  return batching.load(std::memory_order_relaxed);
}
void set_fused_batching(bool on) {
  batching.store(on, std::memory_order_relaxed);
}

bool fused_rows() {
  return rows.load(std::memory_order_relaxed);
}
void set_fused_rows(bool on) {
  rows.store(on, std::memory_order_relaxed);
}

} // namespace bipedmc
