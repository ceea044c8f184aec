find_package(GTest REQUIRED)

# PERIDSIF_SANITIZE: every test runs with the sanitizers' options and the
# suppressions of third-party code (ubsan.supp: CGAL's headers; lsan.supp:
# gmsh's leaks); the label 'sanitize' (below) picks the quick checks.
if(PERIDSIF_SANITIZE)
  set(PERIDSIF_SANITIZER_ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:check_initialization_order=1:strict_init_order=1"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/ubsan.supp"
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()

# peridsif_test(NAME LIBS...): tests/NAME.cc linked with the listed targets
# (module object libraries such as peridsif_fracture, or the whole peridsif).
# Each executable groups many checks: a deal.II process costs about 0.8 s to start.
function(peridsif_test name)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
    return()
  endif()
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      message(STATUS "Skipping ${name}: ${lib} is not built yet")
      return()
    endif()
  endforeach()
  add_executable(${name} ${name}.cc)
  deal_ii_setup_target(${name})
  target_link_libraries(${name} ${ARGN} ${GMSH_LIBRARY} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PERIDSIF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 1500)
  if(PERIDSIF_SANITIZE)
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${PERIDSIF_SANITIZER_ENVIRONMENT}")
  endif()
endfunction()

peridsif_test(test_geometry peridsif_geometry peridsif_base)
peridsif_test(test_restart peridsif_restart peridsif_base)
peridsif_test(test_particles peridsif_particles peridsif_geometry peridsif_base)
peridsif_test(test_plates peridsif_particles peridsif_geometry peridsif_base)
peridsif_test(test_fracture peridsif_fracture peridsif_base)
peridsif_test(test_meshfree peridsif_meshfree peridsif_geometry peridsif_base)
peridsif_test(test_ospd peridsif_ospd peridsif_bonds peridsif_geometry peridsif_base)
peridsif_test(test_growth peridsif_growth peridsif_ospd peridsif_bonds peridsif_geometry peridsif_base)
peridsif_test(test_bond_failure peridsif_growth peridsif_ospd peridsif_bonds peridsif_geometry peridsif_base)
peridsif_test(test_tip_tracking peridsif_growth peridsif_ospd peridsif_bonds peridsif_geometry peridsif_base)
peridsif_test(test_dynamics peridsif_dynamics peridsif_ospd peridsif_bonds peridsif_particles peridsif_geometry peridsif_base)
peridsif_test(test_coupling peridsif_coupling peridsif_solver peridsif_parallel peridsif_restart peridsif_growth peridsif_dynamics peridsif_ospd peridsif_bonds peridsif_particles peridsif_meshfree peridsif_fracture peridsif_io peridsif_geometry peridsif_base)
peridsif_test(test_cli)
if(TARGET test_cli)
  target_compile_definitions(test_cli PRIVATE PERIDSIF_CLI="$<TARGET_FILE:peridsif-cli>")
  add_dependencies(test_cli peridsif-cli)
endif()
# Fuzzed inputs (issue 13): a fixed, seeded set of malformed command lines,
# case files, meshes and histories; each must fail with exit status 1 and one
# line on stderr naming the entry or file. `ctest -L fuzz` runs it alone.
if(TARGET peridsif-cli AND PERIDSIF_PYTHON)
  add_test(NAME fuzz_cli
    COMMAND ${PERIDSIF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_cli.py
            --cli $<TARGET_FILE:peridsif-cli> --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(fuzz_cli PROPERTIES TIMEOUT 1200 LABELS fuzz)
endif()
# The plots of spontaneous crack growth (issue 10): scripts/plot_crack.py on
# synthetic runs (a crack that branches, no growth, many tips, 2 x 10^5 damage
# rows) and its errors (exit status 1, one line on stderr). About 10 s; needs
# matplotlib in ${PERIDSIF_PYTHON}. `ctest -L plots` runs it alone.
if(PERIDSIF_PYTHON AND NOT PERIDSIF_MATPLOTLIB_MISSING)
  add_test(NAME plot_crack
    COMMAND ${PERIDSIF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_crack.py
            --script ${PROJECT_SOURCE_DIR}/scripts/plot_crack.py)
  set_tests_properties(plot_crack PROPERTIES TIMEOUT 120 LABELS plots)
endif()
# scripts/fracture_rates.py (issue 10) on a synthetic run with known rates,
# and its errors; the standard library only. Under a second.
if(PERIDSIF_PYTHON)
  add_test(NAME fracture_rates
    COMMAND ${PERIDSIF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_fracture_rates.py
            --script ${PROJECT_SOURCE_DIR}/scripts/fracture_rates.py)
  set_tests_properties(fracture_rates PROPERTIES TIMEOUT 60 LABELS plots)
endif()
peridsif_test(test_fem peridsif_fem peridsif_restart peridsif_growth peridsif_ospd peridsif_bonds peridsif_fracture peridsif_io peridsif_geometry peridsif_base)
# The distributed FEM model (issue 11): coarse case 1 under mpirun -np 1, 2,
# 3 against the one-process model; its own main (the runs are children of the
# test started through mpirun). `ctest -L mpi` runs it alone.
find_program(PERIDSIF_MPIRUN NAMES mpirun mpiexec)
if(PERIDSIF_MPIRUN AND TARGET peridsif_fem AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_fem_mpi.cc)
  add_executable(test_fem_mpi test_fem_mpi.cc)
  deal_ii_setup_target(test_fem_mpi)
  target_link_libraries(test_fem_mpi peridsif_fem peridsif_restart peridsif_growth peridsif_ospd
    peridsif_bonds peridsif_fracture peridsif_io peridsif_geometry peridsif_base ${GMSH_LIBRARY}
    GTest::gtest)
  target_compile_definitions(test_fem_mpi PRIVATE
    PERIDSIF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PERIDSIF_MPIRUN="${PERIDSIF_MPIRUN}")
  add_test(NAME test_fem_mpi COMMAND test_fem_mpi)
  set_tests_properties(test_fem_mpi PROPERTIES TIMEOUT 1500 LABELS mpi)
endif()

# The installed package works from another deal.II project.
add_test(NAME install_and_find_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 600)
peridsif_test(test_cross_check peridsif)

# The label 'sanitize' (PERIDSIF_SANITIZE=ON only): the quick checks of each
# module under AddressSanitizer + UndefinedBehaviorSanitizer, a few minutes in
# all (CGAL's exact arithmetic is slow there, so the large seedings and plates
# are left to the full suite). Build them with the target
# peridsif_sanitize_tests; run: ctest --test-dir build-sanitize -L sanitize
# A filter that matches no test, or a sanitizer report (also from a child
# process), fails the entry.
if(PERIDSIF_SANITIZE)
  add_custom_target(peridsif_sanitize_tests)
  function(peridsif_sanitize_test name filter)
    if(NOT TARGET ${name})
      return()
    endif()
    add_test(NAME sanitize.${name} COMMAND ${name} --gtest_filter=${filter})
    set_tests_properties(sanitize.${name} PROPERTIES LABELS sanitize TIMEOUT 900
      ENVIRONMENT "${PERIDSIF_SANITIZER_ENVIRONMENT}"
      FAIL_REGULAR_EXPRESSION "PASSED  \\] 0 tests;runtime error:;ERROR: [A-Za-z]+Sanitizer")
    add_dependencies(peridsif_sanitize_tests ${name})
  endfunction()
  # Times: a few seconds to a minute each under the sanitizers (see README).
  peridsif_sanitize_test(test_geometry
    "SegmentsIntersect.*:CrackSeparates.*:Domain.HandMadeRectangleWithHole:Domain.CracksAndTips:Plates.InclinedCrack:Plates.LPlate:Plates.Chen:Plates.BadInput:-SegmentsIntersect.SymmetricAndTimed")
  # The Voronoi tests (2.5 minutes; the CGAL files are built without the
  # vptr check, see ../CMakeLists.txt), but for the lattice cells on the
  # four case plates (another 100 s, the same code as the smaller lattice
  # tests), which the full suite runs.
  peridsif_sanitize_test(test_particles
    "ParticleSet.*:Seeding.SmallIrregularPlateWithHole:Voronoi.*:DomainLocator.*:-Voronoi.LatticeCellsMatchTheTriangulationOnTheCasePlates")
  peridsif_sanitize_test(test_fracture "*:-InteractionIntegral.RecoversRunningCrackK")
  peridsif_sanitize_test(test_meshfree
    "*:-MlsDiffraction.LambdaChoiceOnCrackTipField:MlsTiming.*")
  peridsif_sanitize_test(test_ospd "*")
  peridsif_sanitize_test(test_growth "*")
  peridsif_sanitize_test(test_bond_failure "*")
  peridsif_sanitize_test(test_tip_tracking "*")
  peridsif_sanitize_test(test_restart "*")
  peridsif_sanitize_test(test_dynamics
    "Dynamics.FreeVibrationConservesEnergy:Dynamics.BoundaryConditionErrors:Dynamics.StepLoadKeepsTheEnergyBalanceToRoundOff:Dynamics.NonFiniteValueStopsTheRunAtItsStep:Dynamics.DrivenEdgeFollowsItsVelocityAndKeepsTheEnergyBalance:Dynamics.VelocityEntriesAndTheirErrors:Dynamics.DrivenEdgeConflictsAndQuasiStaticAreRefused")
  peridsif_sanitize_test(test_coupling
    "DsifParameters.*:SkinEffectRule.*:SifCsvWriter.*:PdSifExtractor.*:Westergaard.*:PdSolverCoupling.RestartAfterAFailureGivesTheSameCsv")
  peridsif_sanitize_test(test_fem
    "FemMesh.*:FemParameters.*:FemStatic.BadDomainAndTip:FemStatic.CentreCrackInStripMatchesTada:FemRunning.ReleaseScheduleIsExact:LdlSolve.*")
endif()

# The distributed particle model (issue 11): test_parallel has its own main
# (MPI through deal.II) and runs under mpirun with 1, 2 and 3 processes; as
# root mpirun needs --allow-run-as-root, and more processes than cores
# --oversubscribe. `ctest -L mpi` runs these alone.
find_program(PERIDSIF_MPIRUN NAMES mpirun mpiexec)
if(PERIDSIF_MPIRUN AND TARGET peridsif_parallel)
  add_executable(test_parallel test_parallel.cc)
  deal_ii_setup_target(test_parallel)
  target_link_libraries(test_parallel peridsif_parallel peridsif_ospd peridsif_bonds
    peridsif_particles peridsif_geometry peridsif_base ${GMSH_LIBRARY} GTest::gtest)
  foreach(n 1 2 3)
    add_test(NAME test_parallel_np${n}
      COMMAND ${PERIDSIF_MPIRUN} --allow-run-as-root --oversubscribe -np ${n} $<TARGET_FILE:test_parallel>)
    set_tests_properties(test_parallel_np${n} PROPERTIES TIMEOUT 300 LABELS mpi)
  endforeach()
  # Under the sanitizers as well, on 2 processes: the partition, the halo,
  # the ghost forces and the errors of the distributed model. Address and
  # undefined-behaviour checks only: the leak check at exit reports the
  # allocations OpenMPI, Trilinos and TBB keep until then from libraries
  # already unloaded, whose frames have no names to suppress them by.
  if(PERIDSIF_SANITIZE)
    add_test(NAME sanitize.test_parallel_np2
      COMMAND ${PERIDSIF_MPIRUN} --allow-run-as-root --oversubscribe -np 2 $<TARGET_FILE:test_parallel>)
    set(environment ${PERIDSIF_SANITIZER_ENVIRONMENT})
    list(TRANSFORM environment REPLACE "detect_leaks=1" "detect_leaks=0")
    set_tests_properties(sanitize.test_parallel_np2 PROPERTIES LABELS sanitize TIMEOUT 900
      ENVIRONMENT "${environment}"
      FAIL_REGULAR_EXPRESSION "PASSED  \\] 0 tests;runtime error:;ERROR: [A-Za-z]+Sanitizer")
    add_dependencies(peridsif_sanitize_tests test_parallel)
  endif()
endif()
# The command line under mpirun: coarse case 1 PD on 1, 2 and 3 processes.
if(PERIDSIF_MPIRUN AND TARGET peridsif-cli AND PERIDSIF_PYTHON)
  add_test(NAME mpi_cli
    COMMAND ${PERIDSIF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_cli.py
            --cli $<TARGET_FILE:peridsif-cli> --mpirun ${PERIDSIF_MPIRUN}
            --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_cli)
  set_tests_properties(mpi_cli PROPERTIES TIMEOUT 900 LABELS mpi)
endif()

# Every test's scratch files (std::filesystem::temp_directory_path(), which
# reads TMPDIR) in this build's folder, so that the suites of two builds can
# run at once on one machine without writing into each other's files.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
get_property(peridsif_all_tests DIRECTORY PROPERTY TESTS)
foreach(test ${peridsif_all_tests})
  # (OpenMPI keeps its session folders, and their socket paths, in /tmp)
  set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT "TMPDIR=${CMAKE_CURRENT_BINARY_DIR}/tmp"
    "OMPI_MCA_orte_tmpdir_base=/tmp")
endforeach()
