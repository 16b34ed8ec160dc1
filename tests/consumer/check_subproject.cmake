# cradle as a subproject (cmake -P): configures tests/consumer with
# add_subdirectory(cradle) and no build type; its CMakeLists fails if cradle
# defines tests, benchmarks, the Python module or the README figures, or sets
# the build type. With -DBUILD=ON (CI) it also builds and runs the consumer
# and compares its output and its evaluation (cradle::tools) with the tool's
# built beside it.
#   -DCRADLE_SOURCE_DIR= -DWORK_DIR= [-DCONSUMER_GENERATOR=] [-DCONSUMER_CXX_COMPILER=] [-DBUILD=ON]
cmake_minimum_required(VERSION 3.18)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "failed (${code}): ${command}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
set(configure_args -S ${CRADLE_SOURCE_DIR}/tests/consumer -B ${build}
    -DCRADLE_SOURCE_DIR=${CRADLE_SOURCE_DIR} -DCONSUMER_EXPECTED_BUILD_TYPE=)
if(CONSUMER_GENERATOR)
  list(APPEND configure_args -G ${CONSUMER_GENERATOR})
endif()
if(CONSUMER_CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER})
endif()
run(${CMAKE_COMMAND} ${configure_args})

if(BUILD)
  run(${CMAKE_COMMAND} --build ${build} --parallel 2)
  set(sample ${CRADLE_SOURCE_DIR}/data/sample)
  run(${build}/cradle/cradle estimate --model ${sample}.yaml --log ${sample}_log.csv
      --out ${WORK_DIR}/tool_online.csv --mode online --quiet)
  run(${build}/cradle_consumer ${sample}.yaml ${sample}_log.csv ${WORK_DIR}/consumer_online.csv
      ${WORK_DIR}/tool_online.csv)
  message(STATUS "${last_output}")
  run(${build}/cradle/cradle evaluate --truth ${sample}_truth.csv --estimate ${WORK_DIR}/tool_online.csv)
  set(tool_table "${last_output}")
  run(${build}/cradle_consumer_evaluate ${sample}_truth.csv ${WORK_DIR}/consumer_online.csv)
  if(NOT last_output STREQUAL tool_table)
    message(FATAL_ERROR "the consumer's evaluation differs from the tool's:\n"
                        "${last_output}\n${tool_table}")
  endif()
endif()
