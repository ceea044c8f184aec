cmake_minimum_required(VERSION 3.13)

find_package(deal.II 9.4 REQUIRED
  HINTS ${deal.II_DIR} ${DEAL_II_DIR} $ENV{DEAL_II_DIR})
deal_ii_initialize_cached_variables()

project(peridsif VERSION 0.1.0 LANGUAGES CXX)

option(PERIDSIF_NATIVE "Compile for the host CPU (-march=native)" ON)
option(PERIDSIF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PERIDSIF_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer on every target (use with CMAKE_BUILD_TYPE=Debug); adds the ctest label 'sanitize'" OFF)

# Sanitizers: set before any target, so that the module object libraries, the
# shared library, the program, the tests and the benchmarks all get them. Any
# report is fatal (ASan always is; UBSan's checks are made non-recoverable), so
# a report fails its test. Suppressions: tests/ubsan.supp, tests/lsan.supp.
if(PERIDSIF_SANITIZE)
  if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
    message(WARNING "PERIDSIF_SANITIZE is meant for CMAKE_BUILD_TYPE=Debug (now '${CMAKE_BUILD_TYPE}')")
  endif()
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # The two files that do CGAL's exact clipping and triangulation: without the
  # vptr check. Every operation on an exact (lazy) number goes through virtual
  # calls, and each check there costs a system call (the check's memory probe);
  # this made the sanitizer stage three times slower once the clipping worked
  # tile by tile. The reports the check gives there are CGAL's own downcasts
  # (tests/ubsan.supp); all the other checks stay on in these files too.
  set_source_files_properties(source/particles/domain_locator.cc source/particles/voronoi.cc
    PROPERTIES COMPILE_OPTIONS "-fno-sanitize=vptr")
endif()

include(GNUInstallDirs)

# The library: one object library per module (source/<module>/*.cc), each
# listing the modules it depends on, joined into the shared library peridsif.
# Tests link only the modules they exercise.
set(PERIDSIF_MODULES base perf restart geometry particles parallel bonds ospd dynamics growth meshfree fracture fem coupling io solver crosscheck)
set(PERIDSIF_MODULE_TARGETS)
function(peridsif_module name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/source/${name}/*.cc)
  if(NOT sources)
    return()
  endif()
  add_library(peridsif_${name} OBJECT ${sources})
  set_target_properties(peridsif_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(peridsif_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
    ${GMSH_INCLUDE_DIR})
  deal_ii_setup_target(peridsif_${name})
  if(PERIDSIF_NATIVE)
    target_compile_options(peridsif_${name} PUBLIC -march=native)
  endif()
  set(PERIDSIF_MODULE_TARGETS ${PERIDSIF_MODULE_TARGETS} peridsif_${name} PARENT_SCOPE)
endfunction()

find_library(GMSH_LIBRARY NAMES gmsh REQUIRED)
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
foreach(module ${PERIDSIF_MODULES})
  peridsif_module(${module})
endforeach()
# The bond kernels: vectorised loops (omp simd without the OpenMP runtime);
# reassociation is allowed there, which changes no result between thread
# counts since every particle's sum runs in one fixed order.
# The machine's limits are measured with the same options (the widest vectors),
# and the time step's particle loops are vector loops too.
set_source_files_properties(source/ospd/kernels.cc source/perf/machine_limits.cc
  source/dynamics/integrator.cc PROPERTIES
  COMPILE_OPTIONS "-O3;-fopenmp-simd;-fno-math-errno;-fno-trapping-math;-mprefer-vector-width=512")

# The plots of the cross-check: Debian's interpreter, which has matplotlib
# once python3-matplotlib is installed (the python3 first on PATH may not).
find_program(PERIDSIF_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT PERIDSIF_PYTHON)
  find_program(PERIDSIF_PYTHON NAMES python3)
endif()
execute_process(COMMAND ${PERIDSIF_PYTHON} -c "import matplotlib"
  RESULT_VARIABLE PERIDSIF_MATPLOTLIB_MISSING OUTPUT_QUIET ERROR_QUIET)
if(PERIDSIF_MATPLOTLIB_MISSING)
  message(WARNING "${PERIDSIF_PYTHON} cannot import matplotlib: peridsif cross-check will not "
    "draw its plots (apt-get install python3-matplotlib, or set Cross check/Plot interpreter)")
endif()
# The build a checkpoint names: the version and the source tree's commit at
# configure time; restarting from another build's checkpoint is refused.
execute_process(COMMAND git -C ${CMAKE_CURRENT_SOURCE_DIR} describe --always --dirty
  OUTPUT_VARIABLE PERIDSIF_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT PERIDSIF_GIT_COMMIT)
  set(PERIDSIF_GIT_COMMIT "no-git")
endif()
target_compile_definitions(peridsif_restart PRIVATE
  PERIDSIF_BUILD_ID="${PROJECT_VERSION}-${PERIDSIF_GIT_COMMIT}-${CMAKE_BUILD_TYPE}")
if(TARGET peridsif_crosscheck)
  target_compile_definitions(peridsif_crosscheck PRIVATE
    PERIDSIF_PYTHON="${PERIDSIF_PYTHON}"
    PERIDSIF_SCRIPT_DIRS="${CMAKE_CURRENT_SOURCE_DIR}/scripts:${CMAKE_INSTALL_FULL_DATADIR}/peridsif/scripts")
endif()

set(PERIDSIF_OBJECTS)
foreach(target ${PERIDSIF_MODULE_TARGETS})
  list(APPEND PERIDSIF_OBJECTS $<TARGET_OBJECTS:${target}>)
endforeach()
add_library(peridsif SHARED ${PERIDSIF_OBJECTS})
target_include_directories(peridsif PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
deal_ii_setup_target(peridsif)
target_link_libraries(peridsif ${GMSH_LIBRARY})
if(PERIDSIF_NATIVE)
  target_compile_options(peridsif PUBLIC -march=native)
endif()

# The command-line program.
add_executable(peridsif-cli app/main.cc)
set_target_properties(peridsif-cli PROPERTIES OUTPUT_NAME peridsif)
deal_ii_setup_target(peridsif-cli)
target_link_libraries(peridsif-cli peridsif)
target_compile_definitions(peridsif-cli PRIVATE
  PERIDSIF_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  PERIDSIF_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/peridsif")

# Installation with a CMake package configuration.
install(TARGETS peridsif peridsif-cli EXPORT peridsifTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/peridsif DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY meshes cross_check DESTINATION ${CMAKE_INSTALL_DATADIR}/peridsif)
install(PROGRAMS scripts/plot_dsif.py DESTINATION ${CMAKE_INSTALL_DATADIR}/peridsif/scripts)
install(EXPORT peridsifTargets NAMESPACE peridsif::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peridsif)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/peridsifConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/peridsifConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peridsif)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/peridsifConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/peridsifConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/peridsifConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peridsif)

if(PERIDSIF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(bench)

# The full-resolution cross-checks behind the README's tables (about 85 minutes;
# not part of the test suite): cmake --build build --target cross_check_full
add_custom_target(cross_check_full
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cross_check/run_full.sh $<TARGET_FILE:peridsif-cli>
          ${CMAKE_CURRENT_BINARY_DIR}/cross_check_full
  DEPENDS peridsif-cli USES_TERMINAL
  COMMENT "Full-resolution cross-checks into ${CMAKE_CURRENT_BINARY_DIR}/cross_check_full")
