# Installation (GNUInstallDirs) and the Debian packages (CPack), included by the top
# CMakeLists.txt after every target exists.  README.md, "Installing"; packaging/README.md.
#
#   component runtime     -> package bipedmc:         bin/bipedmc, its man page, share/bipedmc
#                                                     (studies, analysis scripts), the copyright
#   component python      -> package python3-bipedmc: the module, where Debian's python3 imports it
#   component development -> package libbipedmc-dev: the layer libraries (static), their headers,
#                                                     the CMake package bipedmc (bipedmc::sim, ...)
include(CMakePackageConfigHelpers)

# `make install` and cpack's preinstall step do not build `all` first: they install the tree as it
# is built (ctest install and deb_package reuse it; build before installing or packaging).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)

# The layers, exported as bipedmc::<layer> (bipedmc_sim -> bipedmc::sim); bipedmc::options carries
# the include directory, the version and the instruction set; bipedmc::core is all of them.
set(BIPEDMC_EXPORTED_LAYERS bipedmc_model bipedmc_sim bipedmc_uq bipedmc_exec bipedmc_io bipedmc_campaign
                            bipedmc_requirements bipedmc_design bipedmc_tune bipedmc_margin bipedmc_synthesis
                            bipedmc_report bipedmc_app)
foreach(target bipedmc_options bipedmc_core ${BIPEDMC_EXPORTED_LAYERS})
  string(REPLACE "bipedmc_" "" export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
endforeach()

set(BIPEDMC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/bipedmc)
install(TARGETS bipedmc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS bipedmc_options bipedmc_core ${BIPEDMC_EXPORTED_LAYERS} EXPORT bipedmcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
# The public headers, as the layers include them ("sim/simulate.hpp" under include/bipedmc); not
# the command line's nor the Python module's.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bipedmc COMPONENT development
        FILES_MATCHING PATTERN "*.hpp" PATTERN "cli" EXCLUDE PATTERN "python" EXCLUDE)
install(EXPORT bipedmcTargets NAMESPACE bipedmc:: DESTINATION ${BIPEDMC_INSTALL_CMAKEDIR} COMPONENT development)
set(BIPEDMC_CONFIG_MPI ${MPI_CXX_FOUND})
if(NOT BIPEDMC_WITH_MPI)
  set(BIPEDMC_CONFIG_MPI OFF)
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/bipedmcConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/bipedmcConfig.cmake INSTALL_DESTINATION ${BIPEDMC_INSTALL_CMAKEDIR})
# 0.x: a minor version may change the API (CMake's SameMinorVersion).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/bipedmcConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/bipedmcConfig.cmake ${PROJECT_BINARY_DIR}/cmake/bipedmcConfigVersion.cmake
        DESTINATION ${BIPEDMC_INSTALL_CMAKEDIR} COMPONENT development)

# The example studies and the analysis scripts.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/studies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bipedmc/studies COMPONENT runtime
        PATTERN "*.sh" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/analysis/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bipedmc/analysis COMPONENT runtime
        PATTERN "__pycache__" EXCLUDE)

# Each Debian package's copyright and changelog (/usr/share/doc/<package>, Debian policy 12.5
# and 12.7); the changelog generated from packaging/changelog.in, gzip -9n (no name or time stamp).
set(BIPEDMC_PACKAGE_CONTACT "bipedmc maintainers <bipedmc@localhost.localdomain>" CACHE STRING
    "Maintainer of the Debian packages (name <address>): set it to a real address to distribute them")
string(TIMESTAMP BIPEDMC_CHANGELOG_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC) # SOURCE_DATE_EPOCH when set
foreach(package_component bipedmc:runtime libbipedmc-dev:development python3-bipedmc:python)
  string(REPLACE ":" ";" pc ${package_component})
  list(GET pc 0 BIPEDMC_DEB_PACKAGE)
  list(GET pc 1 component)
  if(component STREQUAL "python" AND NOT TARGET bipedmc_python)
    continue()
  endif()
  configure_file(${PROJECT_SOURCE_DIR}/packaging/changelog.in ${PROJECT_BINARY_DIR}/packaging/${BIPEDMC_DEB_PACKAGE}/changelog @ONLY)
  execute_process(COMMAND gzip -9nf ${PROJECT_BINARY_DIR}/packaging/${BIPEDMC_DEB_PACKAGE}/changelog)
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/copyright ${PROJECT_BINARY_DIR}/packaging/${BIPEDMC_DEB_PACKAGE}/changelog.gz
          DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/${BIPEDMC_DEB_PACKAGE} COMPONENT ${component})
endforeach()

# The Python module, where Debian's /usr/bin/python3 imports it: /usr/lib/python3/dist-packages
# for the prefix /usr (the Debian package).  Another prefix needs PYTHONPATH=<prefix>/<this dir>
# (Debian's python3 searches /usr/local/lib/python3.11/dist-packages, not .../python3/...).
set(BIPEDMC_INSTALL_PYTHONDIR lib/python3/dist-packages CACHE STRING
    "Directory under the prefix the Python module bipedmc is installed in")
if(TARGET bipedmc_python)
  install(TARGETS bipedmc_python LIBRARY DESTINATION ${BIPEDMC_INSTALL_PYTHONDIR}/bipedmc COMPONENT python)
  install(FILES ${PROJECT_SOURCE_DIR}/src/python/bipedmc/__init__.py ${PROJECT_SOURCE_DIR}/src/python/bipedmc/__init__.pyi
                ${PROJECT_SOURCE_DIR}/src/python/bipedmc/py.typed ${PROJECT_SOURCE_DIR}/src/python/bipedmc/_stub.py
          DESTINATION ${BIPEDMC_INSTALL_PYTHONDIR}/bipedmc COMPONENT python)
endif()

# The man page, from the command line's own help (help2man: the top-level --help and --version,
# then every command's --help), so that it cannot drift from the tool; gzipped as Debian ships it.
find_program(HELP2MAN_EXECUTABLE help2man)
if(HELP2MAN_EXECUTABLE)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/man/bipedmc.1.gz
                     COMMAND ${CMAKE_COMMAND} -DBIPEDMC=$<TARGET_FILE:bipedmc> -DHELP2MAN=${HELP2MAN_EXECUTABLE}
                             -DOUTPUT=${PROJECT_BINARY_DIR}/man/bipedmc.1 -P ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
                     DEPENDS bipedmc ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
                     COMMENT "Generating the man page bipedmc.1 from bipedmc --help")
  add_custom_target(bipedmc_man ALL DEPENDS ${PROJECT_BINARY_DIR}/man/bipedmc.1.gz)
  install(FILES ${PROJECT_BINARY_DIR}/man/bipedmc.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT runtime)
else()
  message(STATUS "bipedmc: help2man not found: no man page (.ci/install-deps installs it)")
endif()

# The Debian packages: cpack -G DEB in the build directory (after a full build), one .deb per component.
set(CPACK_PACKAGE_NAME bipedmc)
set(CPACK_PACKAGE_VENDOR "bipedmc")
set(CPACK_PACKAGE_CONTACT "${BIPEDMC_PACKAGE_CONTACT}")
# No CPACK_PACKAGE_DESCRIPTION_SUMMARY: each package's description starts with its own synopsis.
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime development)
if(TARGET bipedmc_python)
  list(APPEND CPACK_COMPONENTS_ALL python)
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON) # dpkg-shlibdeps: the shared libraries' packages
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME bipedmc)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION science)
string(CONCAT CPACK_DEBIAN_RUNTIME_DESCRIPTION
    "Monte Carlo robustness of a five-link biped's sliding mode control\n"
    "Closed-loop simulation of the five-link planar biped of Mu and Wu (2004) in\n"
    "the double support phase under its sliding mode controller, Monte Carlo\n"
    "robustness campaigns with a worst-case search, requirements, margins and\n"
    "reports (Markdown, JSON and a self-contained HTML page), stored in HDF5.")
if(TARGET bipedmc_python)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-bipedmc)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
  # The module is built for one Python version (its ABI tag): python3 of that minor version.
  math(EXPR BIPEDMC_PYTHON_NEXT_MINOR "${Python3_VERSION_MINOR} + 1")
  set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS
      "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}), python3 (<< ${Python3_VERSION_MAJOR}.${BIPEDMC_PYTHON_NEXT_MINOR})")
  string(CONCAT CPACK_DEBIAN_PYTHON_DESCRIPTION
      "Python interface of bipedmc\n"
      "The bipedmc engine as a Python 3 module: studies, closed-loop simulations\n"
      "and campaigns from Python, with the results as arrays.")
endif()
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME libbipedmc-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_SECTION libdevel)
set(BIPEDMC_DEV_DEPENDS "libeigen3-dev, libboost-dev, libhdf5-dev, libnlopt-dev, libsleef-dev, nlohmann-json3-dev, libtoml11-dev, pkg-config")
if(BIPEDMC_CONFIG_MPI)
  string(APPEND BIPEDMC_DEV_DEPENDS ", libopenmpi-dev")
endif()
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS "${BIPEDMC_DEV_DEPENDS}")
string(CONCAT CPACK_DEBIAN_DEVELOPMENT_DESCRIPTION
    "bipedmc's libraries and headers, with a CMake package\n"
    "The layers of bipedmc (model, sim, campaign, report, ...) as static\n"
    "libraries with their headers, and the CMake package bipedmc:\n"
    "find_package(bipedmc) and bipedmc::sim.")
include(CPack)
