#include "sim/fused_batching.hpp"

#include <atomic>

namespace bipedmc {

namespace {
std::atomic<bool> batching{true};
} // namespace

bool fused_batching() {
  return batching.load(std::memory_order_relaxed);
}
void set_fused_batching(bool on) {
  batching.store(on, std::memory_order_relaxed);
}

} // namespace bipedmc
