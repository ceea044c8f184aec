# Benchmarks live in the command-line program (`peridsif benchmark`); this
# folder holds micro-benchmarks built with Google Benchmark when it is found.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB PERIDSIF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
  foreach(source ${PERIDSIF_BENCH_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    deal_ii_setup_target(${name})
    target_link_libraries(${name} peridsif benchmark::benchmark)
  endforeach()
endif()
