find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(cradle_tests
  test_util.cc
  csv_test.cc
  atomic_file_test.cc
  parallel_for_test.cc
  kinematics_test.cc
  estimator_options_test.cc
  model_test.cc
  scenario_test.cc
  simulator_test.cc
  tactile_log_test.cc
  state_file_test.cc
  direct_estimator_test.cc
  evaluation_test.cc
  block_tridiagonal_test.cc
  ring_deque_test.cc
  residuals_test.cc
  motion_prior_tuner_test.cc
  chain_test.cc
  chain_problem_test.cc
  window_estimator_test.cc
  batch_estimator_test.cc
  log_estimator_test.cc
  plot_test.cc
  hostile_input_test.cc
  degenerate_test.cc
  cradle_main_test.cc
  forces_cli_test.cc
  streaming_test.cc
  contact_forces_test.cc
  slip_events_test.cc
)
target_include_directories(cradle_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Ceres: the tests compare against ceres::Solver (libcradle keeps Ceres private).
target_link_libraries(cradle_tests PRIVATE cradle::tools Ceres::ceres GTest::gtest_main)
target_compile_options(cradle_tests PRIVATE ${CRADLE_WARNINGS})
target_compile_definitions(cradle_tests PRIVATE
  CRADLE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  CRADLE_HOSTILE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/hostile"
  CRADLE_TOOL_PATH="$<TARGET_FILE:cradle_tool>")
add_dependencies(cradle_tests cradle_tool)
# Golden tests (suites named *Golden) compare outputs byte for byte with
# committed files (the bundled logs, the README figures' data): any change
# of the numerics fails them until those files are regenerated. They carry
# the CTest label `golden`, so `ctest -LE golden` runs everything else while
# numerics change; plain `ctest` runs them too.
gtest_discover_tests(cradle_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Golden.*")
gtest_discover_tests(cradle_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "*Golden.*"
  PROPERTIES LABELS golden)
add_subdirectory(fuzz)

# The installed package: `cmake --install` into a temporary prefix, then a
# small project using find_package(cradle) runs the README's online-API
# example and must give the tool's `--mode online` numbers.
if(CRADLE_INSTALL)
  add_test(NAME installed_package
    COMMAND ${CMAKE_COMMAND}
      -DCRADLE_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCRADLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/installed_package
      -DCRADLE_TOOL=$<TARGET_FILE:cradle_tool>
      -DCONSUMER_GENERATOR=${CMAKE_GENERATOR}
      -DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}
      "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
      -DCONSUMER_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_installed.cmake)
endif()

# As a subproject (add_subdirectory) cradle must leave the parent's build
# type alone and build neither tests nor benchmarks: configured, not built.
add_test(NAME subproject_configure
  COMMAND ${CMAKE_COMMAND}
    -DCRADLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/subproject_configure
    -DCONSUMER_GENERATOR=${CMAKE_GENERATOR}
    -DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_subproject.cmake)

# The Python module, with the interpreter it was built for.
if(CRADLE_BUILD_PYTHON)
  add_test(NAME python_module
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_cradle.py -v)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
    "PYTHONPATH=$<TARGET_FILE_DIR:cradle_python>;CRADLE_TOOL=$<TARGET_FILE:cradle_tool>;CRADLE_DATA_DIR=${PROJECT_SOURCE_DIR}/data;CRADLE_README=${PROJECT_SOURCE_DIR}/README.md")
endif()
