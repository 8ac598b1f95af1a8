#include "sim/fused_rows.hpp"

#include <atomic>

namespace bipedmc {

namespace {
std::atomic<bool> rows{true};
} // namespace

bool fused_rows() {
  return rows.load(std::memory_order_relaxed);
}
void set_fused_rows(bool on) {
  rows.store(on, std::memory_order_relaxed);
}

} // namespace bipedmc
