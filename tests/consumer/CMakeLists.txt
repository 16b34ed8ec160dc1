# A program using cradle as its users do: against an installed package
# (find_package; CMAKE_PREFIX_PATH names the prefix) or, with
# -DCRADLE_SOURCE_DIR=..., as a subproject (add_subdirectory).
cmake_minimum_required(VERSION 3.18)
project(cradle_consumer LANGUAGES CXX)

if(CRADLE_SOURCE_DIR)
  add_subdirectory(${CRADLE_SOURCE_DIR} cradle)
  # A subproject builds the library and the tool only, under the parent's
  # build type.
  foreach(target cradle_tests cradle_mode_table readme_figures cradle_python)
    if(TARGET ${target})
      message(FATAL_ERROR "cradle as a subproject defines '${target}'")
    endif()
  endforeach()
  if(NOT "${CMAKE_BUILD_TYPE}" STREQUAL "${CONSUMER_EXPECTED_BUILD_TYPE}")
    message(FATAL_ERROR "cradle as a subproject changed the build type to '${CMAKE_BUILD_TYPE}'")
  endif()
else()
  find_package(cradle 0.2 CONFIG REQUIRED)
  message(STATUS "cradle ${cradle_VERSION} from ${cradle_DIR}")
endif()

# The estimator needs the core library alone; the evaluation is a tool's.
add_executable(cradle_consumer main.cc)
target_link_libraries(cradle_consumer PRIVATE cradle::cradle)
add_executable(cradle_consumer_evaluate evaluate.cc)
target_link_libraries(cradle_consumer_evaluate PRIVATE cradle::tools)
