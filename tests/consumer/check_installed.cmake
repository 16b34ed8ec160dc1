# ctest's installed_package test (cmake -P): installs the build tree into a
# temporary prefix, builds tests/consumer against it with find_package alone,
# runs it on the bundled sample and requires the tool's `--mode online`
# estimate, number for number, and the tool's evaluation of it (cradle::tools).
#   -DCRADLE_BUILD_DIR= -DCRADLE_SOURCE_DIR= -DWORK_DIR= -DCRADLE_TOOL=
#   -DCONSUMER_GENERATOR= -DCONSUMER_CXX_COMPILER= -DCONSUMER_CXX_FLAGS= -DCONSUMER_BUILD_TYPE=
cmake_minimum_required(VERSION 3.18)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "failed (${code}): ${command}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

run(${CMAKE_COMMAND} --install ${CRADLE_BUILD_DIR} --prefix ${prefix})
foreach(file include/cradle/window_estimator.h include/cradle/state.h include/cradle/version.h
             bin/cradle)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()
file(GLOB_RECURSE config ${prefix}/*/cradleConfig.cmake)
file(GLOB_RECURSE config_version ${prefix}/*/cradleConfigVersion.cmake)
if(NOT config OR NOT config_version)
  message(FATAL_ERROR "no cradleConfig.cmake / cradleConfigVersion.cmake under ${prefix}")
endif()
# The installed headers stand alone: nothing from the solver or the YAML parser.
file(GLOB headers ${prefix}/include/cradle/*.h)
foreach(header ${headers})
  file(STRINGS ${header} includes REGEX "^#include")
  foreach(line ${includes})
    if(line MATCHES "ceres|glog|yaml")
      message(FATAL_ERROR "${header}: ${line}")
    endif()
    if(line MATCHES "#include \"([^\"]+)\"" AND NOT CMAKE_MATCH_1 MATCHES "^(Eigen|cradle)/")
      message(FATAL_ERROR "${header} includes ${CMAKE_MATCH_1}, which is not installed")
    endif()
  endforeach()
endforeach()

# The installed tool runs from the prefix (the libraries' code is linked into it).
run(${prefix}/bin/cradle --version)
run(${prefix}/bin/cradle estimate --model ${CRADLE_SOURCE_DIR}/data/sample.yaml
    --log ${CRADLE_SOURCE_DIR}/data/sample_log.csv --out ${WORK_DIR}/tool_online.csv
    --mode online --quiet)

set(configure_args -S ${CRADLE_SOURCE_DIR}/tests/consumer -B ${build}
    -DCMAKE_PREFIX_PATH=${prefix})
if(CONSUMER_GENERATOR)
  list(APPEND configure_args -G ${CONSUMER_GENERATOR})
endif()
if(CONSUMER_CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER})
endif()
if(CONSUMER_CXX_FLAGS)  # a sanitizer build's flags: the library needs their runtime
  list(APPEND configure_args "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}")
endif()
if(CONSUMER_BUILD_TYPE)
  list(APPEND configure_args -DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE})
endif()
run(${CMAKE_COMMAND} ${configure_args})
string(REPLACE "." "\\." version_pattern "${CRADLE_VERSION}")
if(NOT last_output MATCHES "cradle ${version_pattern} from ${prefix}/")
  message(FATAL_ERROR "the consumer did not find the installed package:\n${last_output}")
endif()
run(${CMAKE_COMMAND} --build ${build})
file(GLOB_RECURSE consumer ${build}/cradle_consumer)
run(${consumer} ${CRADLE_SOURCE_DIR}/data/sample.yaml ${CRADLE_SOURCE_DIR}/data/sample_log.csv
    ${WORK_DIR}/consumer_online.csv ${WORK_DIR}/tool_online.csv)
message(STATUS "${last_output}")
# The same numbers with the same writer: the same file.
run(${CMAKE_COMMAND} -E compare_files ${WORK_DIR}/consumer_online.csv ${WORK_DIR}/tool_online.csv)

# cradle::tools: the consumer's evaluation of its estimate is the tool's.
run(${prefix}/bin/cradle evaluate --truth ${CRADLE_SOURCE_DIR}/data/sample_truth.csv
    --estimate ${WORK_DIR}/tool_online.csv)
set(tool_table "${last_output}")
file(GLOB_RECURSE consumer_evaluate ${build}/cradle_consumer_evaluate)
run(${consumer_evaluate} ${CRADLE_SOURCE_DIR}/data/sample_truth.csv
    ${WORK_DIR}/consumer_online.csv)
if(NOT last_output STREQUAL tool_table)
  message(FATAL_ERROR "the consumer's evaluation differs from the tool's:\n"
                      "${last_output}\n${tool_table}")
endif()
