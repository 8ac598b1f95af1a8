#include "exec/thread_count.hpp"

#include <omp.h>

namespace bipedmc {

int thread_count(int requested, int configured) {
  if (requested > 0) return requested;
  if (configured > 0) return configured;
  return omp_get_max_threads();
}

} // namespace bipedmc
