find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(cradle_tests
  test_util.cc
  csv_test.cc
  atomic_file_test.cc
  output_checks_test.cc
  parallel_for_test.cc
  kinematics_test.cc
  chain_geometry_test.cc
  chain_batch_estimator_test.cc
  chain_window_smoother_test.cc
  chain_direct_estimator_test.cc
  chain_log_estimator_test.cc
  chain_forces_test.cc
  least_friction_test.cc
  chain_state_file_test.cc
  chain_statics_test.cc
  chain_simulator_test.cc
  estimator_options_test.cc
  model_test.cc
  scenario_test.cc
  simulator_test.cc
  tactile_log_test.cc
  state_file_test.cc
  state_test.cc
  direct_estimator_test.cc
  evaluation_test.cc
  median_test.cc
  block_tridiagonal_test.cc
  ring_deque_test.cc
  residuals_test.cc
  motion_prior_tuner_test.cc
  model_mixture_test.cc
  chain_test.cc
  chain_problem_test.cc
  gauss_newton_test.cc
  incremental_smoother_test.cc
  marginalization_test.cc
  update_transaction_test.cc
  chain_inputs_test.cc
  sample_start_test.cc
  estimate_row_test.cc
  consider_covariance_test.cc
  stuck_sensor_watch_test.cc
  window_estimator_test.cc
  batch_estimator_test.cc
  log_estimator_test.cc
  time_unit_test.cc
  plot_test.cc
  plot_contacts_test.cc
  hostile_input_test.cc
  degenerate_test.cc
  cradle_main_test.cc
  forces_cli_test.cc
  streaming_test.cc
  contact_forces_test.cc
  normal_cdf_test.cc
  slip_events_test.cc
  chi_square_test.cc
  force_file_test.cc
  ground_truth_test.cc
)
# The tests reach internals (the chain, the block-tridiagonal solver, the
# atomic writer): they link the objects, with the internal headers, rather
# than the shared libraries, which export the public API only. Ceres: the
# tests compare against ceres::Solver (libcradle keeps Ceres private).
target_link_libraries(cradle_tests PRIVATE cradle_internal Ceres::ceres GTest::gtest_main)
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
# example and must give the tool's `--mode online` numbers (and the installed
# Python package, when built, the tool's file).
if(CRADLE_INSTALL)
  add_test(NAME installed_package
    COMMAND ${CMAKE_COMMAND}
      -DCRADLE_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCRADLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/installed_package
      -DCRADLE_TOOL=$<TARGET_FILE:cradle_tool>
      -DCRADLE_VERSION=${PROJECT_VERSION}
      -DCONSUMER_GENERATOR=${CMAKE_GENERATOR}
      -DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}
      "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
      -DCONSUMER_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -DPYTHON_EXECUTABLE=$<$<BOOL:${CRADLE_BUILD_PYTHON}>:${Python_EXECUTABLE}>
      -DCRADLE_PYTHON_INSTALL_DIR=${CRADLE_PYTHON_INSTALL_DIR}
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
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CRADLE_TOOL=$<TARGET_FILE:cradle_tool>;CRADLE_DATA_DIR=${PROJECT_SOURCE_DIR}/data;CRADLE_README=${PROJECT_SOURCE_DIR}/README.md")

  # `pip install .` into a fresh venv in the build tree (a second, static
  # build of the library and the module: several minutes), then the README's
  # Python example and estimate_file with that venv's python (its CMake build
  # directory is kept: a rerun builds incrementally).
  set(pip_cmake_args "-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}")
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    string(APPEND pip_cmake_args " -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
  endif()
  add_test(NAME pip_install
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_pip_install.py)
  set_tests_properties(pip_install PROPERTIES
    ENVIRONMENT "CRADLE_SOURCE_DIR=${PROJECT_SOURCE_DIR};WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/pip_install;CRADLE_TOOL=$<TARGET_FILE:cradle_tool>;CRADLE_BUILD_PYTHONPATH=${CMAKE_BINARY_DIR}/python;CMAKE_ARGS=${pip_cmake_args}"
    TIMEOUT 3600
    LABELS slow)
endif()

# The README's and docs/' examples rerun, their printed numbers compared with
# the text, and their C++ snippets compiled (tests/docs/check_docs.py says
# how a document marks them). The examples call the tool, the mode table and
# the Python module, so it needs all three.
if(CRADLE_BUILD_PYTHON AND TARGET cradle_mode_table)
  add_test(NAME docs_examples
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_docs.py
      --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR}
      --cxx ${CMAKE_CXX_COMPILER} -I ${PROJECT_SOURCE_DIR}/include
      -I ${CRADLE_GENERATED_INCLUDE_DIR} -I ${EIGEN3_INCLUDE_DIR})
  set_tests_properties(docs_examples PROPERTIES
    DEPENDS python_module TIMEOUT 900)
endif()
# The checker itself: it must fail on each kind of drift it guards against.
if(CRADLE_BUILD_PYTHON)
  add_test(NAME docs_checker
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_docs_test.py)
  set_tests_properties(docs_checker PROPERTIES
    ENVIRONMENT "CXX_FOR_SNIPPETS=${CMAKE_CXX_COMPILER}")
endif()
