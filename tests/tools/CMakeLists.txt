# Measurement tools (not tests): built on request, never registered with ctest.
add_executable(bipedmc_work_precision work_precision.cpp)
target_link_libraries(bipedmc_work_precision PRIVATE bipedmc_core)
target_compile_definitions(bipedmc_work_precision PRIVATE BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(NOT BIPEDMC_BUILD_TOOLS)
  set_target_properties(bipedmc_work_precision PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()

# The sampled-data loop's work-precision diagram (results/sampled_stepper/README.md).
add_executable(bipedmc_sampled_work_precision sampled_work_precision.cpp)
target_link_libraries(bipedmc_sampled_work_precision PRIVATE bipedmc_core)
target_compile_definitions(bipedmc_sampled_work_precision PRIVATE BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(NOT BIPEDMC_BUILD_TOOLS)
  set_target_properties(bipedmc_sampled_work_precision PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()

# The cost of the checksummed campaign file (issue #31, results/performance.md "Issue #31").
add_executable(bipedmc_campaign_file_cost campaign_file_cost.cpp)
target_link_libraries(bipedmc_campaign_file_cost PRIVATE bipedmc_core)
target_compile_definitions(bipedmc_campaign_file_cost PRIVATE BIPEDMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(NOT BIPEDMC_BUILD_TOOLS)
  set_target_properties(bipedmc_campaign_file_cost PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()
