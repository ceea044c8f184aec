# A project that uses an installed PeriDSIF through find_package.
cmake_minimum_required(VERSION 3.13)
find_package(deal.II 9.4 REQUIRED)
deal_ii_initialize_cached_variables()
project(peridsif_consumer CXX)
find_package(peridsif REQUIRED)
add_executable(consumer main.cc)
deal_ii_setup_target(consumer)
target_link_libraries(consumer peridsif::peridsif)
