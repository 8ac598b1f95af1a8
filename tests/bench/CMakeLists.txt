# Google Benchmark suite (results/performance.md, "Benchmarks"); Debian's libbenchmark-dev.
find_package(benchmark REQUIRED)

add_executable(bipedmc_bench bench_bipedmc.cpp)
target_link_libraries(bipedmc_bench PRIVATE bipedmc_core benchmark::benchmark)
target_compile_definitions(bipedmc_bench PRIVATE BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Runs every benchmark once, briefly: fails only when a benchmark crashes (or its setup
# throws), never on a time.  --benchmark_min_time is a plain number of seconds up to
# Google Benchmark 1.7 (Debian 12 has 1.7.1); 1.8 also accepts "0.01s".
add_test(NAME bench_smoke COMMAND bipedmc_bench --benchmark_min_time=0.01)
set_tests_properties(bench_smoke PROPERTIES TIMEOUT 600)

# The maintained library on the same closed loop (results/performance.md, "The library
# first"): SUNDIALS' CVODE and ARKODE against the project's steppers.  A measurement tool,
# built with the suite, never run by ctest.  Debian's libsundials-dev.
find_package(SUNDIALS CONFIG)
if(SUNDIALS_FOUND)
  add_executable(bipedmc_sundials_compare sundials_compare.cpp)
  target_link_libraries(bipedmc_sundials_compare PRIVATE bipedmc_core SUNDIALS::cvode_shared SUNDIALS::arkode_shared
                        SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
  target_compile_definitions(bipedmc_sundials_compare PRIVATE BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT BIPEDMC_BUILD_TOOLS)
    set_target_properties(bipedmc_sundials_compare PROPERTIES EXCLUDE_FROM_ALL TRUE)
  endif()
endif()
