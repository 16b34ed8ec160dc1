add_executable(cradle_mode_table mode_table.cc)
target_link_libraries(cradle_mode_table PRIVATE cradle::tools)
target_compile_options(cradle_mode_table PRIVATE ${CRADLE_WARNINGS})

find_package(benchmark REQUIRED)
add_executable(cradle_online_benchmark online_update_benchmark.cc)
target_link_libraries(cradle_online_benchmark PRIVATE cradle::tools benchmark::benchmark)
target_compile_options(cradle_online_benchmark PRIVATE ${CRADLE_WARNINGS})

add_executable(cradle_accuracy_benchmark accuracy_benchmark.cc slipping_cells.cc truth_reference.cc)
# Its reference filters use the motion models of src/solver/white_noise.h, its
# tables src/util/median.h: the internal library and headers.
target_link_libraries(cradle_accuracy_benchmark PRIVATE cradle_internal)
target_compile_options(cradle_accuracy_benchmark PRIVATE ${CRADLE_WARNINGS})
target_compile_definitions(cradle_accuracy_benchmark PRIVATE CRADLE_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

add_executable(cradle_throughput_benchmark throughput_benchmark.cc)
target_link_libraries(cradle_throughput_benchmark PRIVATE cradle::tools)
target_compile_options(cradle_throughput_benchmark PRIVATE ${CRADLE_WARNINGS})
target_compile_definitions(cradle_throughput_benchmark PRIVATE CRADLE_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

add_executable(cradle_person_benchmark person_cells.cc truth_reference.cc)
# The references of the accuracy benchmark (truth_reference.h) and the
# contacted part's model: the internal library and headers.
target_link_libraries(cradle_person_benchmark PRIVATE cradle_internal)
target_compile_options(cradle_person_benchmark PRIVATE ${CRADLE_WARNINGS})
add_executable(cradle_three_arms_benchmark three_arms_cells.cc truth_reference.cc)
# The references of the accuracy benchmark and the chain geometry: the
# internal library and headers.
target_link_libraries(cradle_three_arms_benchmark PRIVATE cradle_internal)
target_compile_options(cradle_three_arms_benchmark PRIVATE ${CRADLE_WARNINGS})
add_executable(cradle_chain_forces_benchmark chain_forces_cells.cc)
target_link_libraries(cradle_chain_forces_benchmark PRIVATE cradle::tools)
target_compile_options(cradle_chain_forces_benchmark PRIVATE ${CRADLE_WARNINGS})
add_executable(cradle_soak_benchmark soak_benchmark.cc)
target_link_libraries(cradle_soak_benchmark PRIVATE cradle::tools)
target_compile_options(cradle_soak_benchmark PRIVATE ${CRADLE_WARNINGS})
target_compile_definitions(cradle_soak_benchmark PRIVATE CRADLE_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# The results files name the commit they were measured at (SourceCommit).
foreach(benchmark cradle_accuracy_benchmark cradle_throughput_benchmark cradle_soak_benchmark
                  cradle_person_benchmark cradle_three_arms_benchmark cradle_chain_forces_benchmark
                  cradle_online_benchmark cradle_mode_table)
  target_compile_definitions(${benchmark} PRIVATE CRADLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
