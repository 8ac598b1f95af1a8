# The Python module bipedmc (src/python/README.md): the package directory
# build/python/bipedmc holds __init__.py, the stub __init__.pyi, py.typed and the compiled
# engine _core.<abi>.so, so that `PYTHONPATH=build/python python3 -c "import bipedmc"` works
# from the build tree without installing anything.
set(BIPEDMC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/bipedmc)

# A Python extension is a shared object: the layers it links are position-independent code
# (the executables keep their flags).
set_target_properties(bipedmc_model bipedmc_sim bipedmc_uq bipedmc_exec bipedmc_io bipedmc_campaign bipedmc_requirements bipedmc_design
                      bipedmc_tune bipedmc_margin bipedmc_synthesis bipedmc_report bipedmc_app PROPERTIES POSITION_INDEPENDENT_CODE ON)

# No link-time optimisation (pybind11 adds it unless this is defined): the layers are plain objects.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(bipedmc_python MODULE ${CMAKE_CURRENT_SOURCE_DIR}/module.cpp)
target_link_libraries(bipedmc_python PRIVATE bipedmc_core)
set_target_properties(bipedmc_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${BIPEDMC_PYTHON_DIR})

# The pure-Python part, copied next to the extension at build time.
set(BIPEDMC_PYTHON_FILES __init__.py __init__.pyi py.typed _stub.py)
set(copied)
foreach(f ${BIPEDMC_PYTHON_FILES})
  add_custom_command(OUTPUT ${BIPEDMC_PYTHON_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/bipedmc/${f} ${BIPEDMC_PYTHON_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bipedmc/${f})
  list(APPEND copied ${BIPEDMC_PYTHON_DIR}/${f})
endforeach()
add_custom_target(bipedmc_python_files ALL DEPENDS ${copied})
add_dependencies(bipedmc_python bipedmc_python_files)

# The pytest suite (tests/python), one ctest entry; RUN_SERIAL because one test measures
# that threads > 1 run in parallel (CPU time against wall time).
if(BIPEDMC_BUILD_TESTS)
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python_module PROPERTIES
    RUN_SERIAL TRUE TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;BIPEDMC_BINARY=$<TARGET_FILE:bipedmc>;BIPEDMC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
