cmake_minimum_required(VERSION 3.18)
project(cradle VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CRADLE_BUILD_TESTS "Build the unit tests" ON)
option(CRADLE_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(CRADLE_BUILD_FUZZERS "Build the libFuzzer targets (clang, with -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS)" OFF)

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(glog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)

set(CRADLE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

add_library(cradle
  src/csv.cc
  src/atomic_file.cc
  src/yaml_util.cc
  src/kinematics.cc
  src/model.cc
  src/scenario.cc
  src/simulator.cc
  src/tactile_log.cc
  src/state_file.cc
  src/direct_estimator.cc
  src/evaluation.cc
  src/block_tridiagonal.cc
  src/motion_prior_tuner.cc
  src/chain.cc
  src/window_estimator.cc
  src/log_estimator.cc
  src/plot.cc
)
add_library(cradle::cradle ALIAS cradle)
target_include_directories(cradle PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cradle PUBLIC Ceres::ceres Eigen3::Eigen glog::glog
                             PRIVATE yaml-cpp)
target_compile_options(cradle PRIVATE ${CRADLE_WARNINGS})

add_executable(cradle_tool src/cradle_main.cc)
set_target_properties(cradle_tool PROPERTIES OUTPUT_NAME cradle)
target_link_libraries(cradle_tool PRIVATE cradle::cradle CLI11::CLI11)
target_compile_options(cradle_tool PRIVATE ${CRADLE_WARNINGS})

if(CRADLE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(CRADLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The figures shown in the README: `cmake --build build --target readme_figures`
# regenerates data/figures/*.png from the bundled sample (a test checks that
# the committed ones are what the current code draws).
set(CRADLE_README_WORK ${CMAKE_BINARY_DIR}/readme_figures)
add_custom_target(readme_figures
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CRADLE_README_WORK}
  COMMAND cradle_tool estimate --model ${PROJECT_SOURCE_DIR}/data/sample.yaml
          --log ${PROJECT_SOURCE_DIR}/data/sample_log.csv --out ${CRADLE_README_WORK}/batch.csv
          --mode batch --quiet
  COMMAND cradle_tool estimate --model ${PROJECT_SOURCE_DIR}/data/sample.yaml
          --log ${PROJECT_SOURCE_DIR}/data/sample_log.csv --out ${CRADLE_README_WORK}/online.csv
          --mode online --quiet
  COMMAND cradle_tool plot --model ${PROJECT_SOURCE_DIR}/data/sample.yaml
          --truth ${PROJECT_SOURCE_DIR}/data/sample_truth.csv
          --estimate ${CRADLE_README_WORK}/batch.csv --estimate ${CRADLE_README_WORK}/online.csv
          --label batch --label online --out ${CRADLE_README_WORK}/figures
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_SOURCE_DIR}/data/figures
  COMMAND ${CMAKE_COMMAND} -E copy ${CRADLE_README_WORK}/figures/links.png
          ${CRADLE_README_WORK}/figures/snapshots.png ${PROJECT_SOURCE_DIR}/data/figures/
  DEPENDS cradle_tool
  COMMENT "Regenerating the README figures in data/figures")
