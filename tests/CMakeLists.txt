find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(cradle_tests
  test_util.cc
  csv_test.cc
  atomic_file_test.cc
  kinematics_test.cc
  model_test.cc
  scenario_test.cc
  simulator_test.cc
  tactile_log_test.cc
  state_file_test.cc
  direct_estimator_test.cc
  evaluation_test.cc
  block_tridiagonal_test.cc
  residuals_test.cc
  motion_prior_tuner_test.cc
  chain_test.cc
  window_estimator_test.cc
  log_estimator_test.cc
  plot_test.cc
  hostile_input_test.cc
  degenerate_test.cc
  cradle_main_test.cc
)
target_include_directories(cradle_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cradle_tests PRIVATE cradle::cradle GTest::gtest_main)
target_compile_options(cradle_tests PRIVATE ${CRADLE_WARNINGS})
target_compile_definitions(cradle_tests PRIVATE
  CRADLE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  CRADLE_HOSTILE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/hostile"
  CRADLE_TOOL_PATH="$<TARGET_FILE:cradle_tool>")
add_dependencies(cradle_tests cradle_tool)
gtest_discover_tests(cradle_tests DISCOVERY_TIMEOUT 60)
add_subdirectory(fuzz)
