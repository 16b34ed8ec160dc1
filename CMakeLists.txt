cmake_minimum_required(VERSION 3.18)
project(cradle VERSION 0.2.0 LANGUAGES CXX)

# Built on its own, cradle builds its tests, benchmarks, the Python module and
# the README figures; inside another project (add_subdirectory) only the
# library and the tool, and it leaves the build type to the parent.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(CRADLE_IS_TOP_LEVEL ON)
else()
  set(CRADLE_IS_TOP_LEVEL OFF)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(CRADLE_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(CRADLE_IS_TOP_LEVEL AND NOT DEFINED BUILD_SHARED_LIBS)
  option(BUILD_SHARED_LIBS "Build libcradle and libcradle_tools as shared libraries" ON)
endif()
option(CRADLE_BUILD_TOOL "Build the cradle command-line tool" ON)
option(CRADLE_BUILD_TESTS "Build the unit tests" ${CRADLE_IS_TOP_LEVEL})
option(CRADLE_BUILD_BENCHMARKS "Build the benchmarks" ${CRADLE_IS_TOP_LEVEL})
option(CRADLE_BUILD_FUZZERS "Build the libFuzzer targets (clang, with -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS)" OFF)
option(CRADLE_INSTALL "Install the library, headers, tool and CMake package" ${CRADLE_IS_TOP_LEVEL})
if(CRADLE_BUILD_TESTS AND NOT CRADLE_BUILD_TOOL)
  message(FATAL_ERROR "CRADLE_BUILD_TESTS needs CRADLE_BUILD_TOOL (the tests run the tool)")
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
if(CRADLE_BUILD_TOOL)
  find_package(CLI11 REQUIRED)
endif()

include(GNUInstallDirs)

set(CRADLE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# cradle/version.h, generated from include/cradle/version.h.in.
set(CRADLE_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
configure_file(include/cradle/version.h.in ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/version.h @ONLY)

include(GenerateExportHeader)

# Only the public API (include/cradle, marked CRADLE_EXPORT and
# CRADLE_TOOLS_EXPORT) leaves the shared libraries: everything is compiled
# with hidden visibility, so that internals can change without changing the
# ABI and cannot clash with a user's symbols.
#
# Each source is compiled once, into the object libraries below, and linked
# from them into libcradle and libcradle_tools and into cradle_internal, a
# static library of the same objects for what calls internal functions: the
# tests, the fuzz targets, the accuracy benchmark, the tool and the Python
# module (as Ceres links its tests to the objects, not to the shared
# library). The tool and the module use it rather than the shared libraries
# because the file writer keeps process-wide state (the temporary files a
# signal removes, whether an output's reader has gone) that must be the one
# the library's writers fill.
set(CRADLE_HIDDEN_PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  POSITION_INDEPENDENT_CODE ON)

# The internal helpers both libraries and the tool share: files written
# atomically, CSV numbers, typed YAML access, threads, general math, the
# tool's output checks. A static library, so that each user links only the
# pieces it calls; libcradle and libcradle_tools each hold their own hidden
# copy.
# The chain geometry (internal) is here too: libcradle and the simulator in
# libcradle_tools both use it, each with its own hidden copy.
add_library(cradle_util STATIC
  src/model/chain_geometry.cc
  src/model/chain_statics.cc
  src/model/least_friction.cc
  src/util/csv.cc
  src/util/atomic_file.cc
  src/util/output_checks.cc
  src/util/parallel_for.cc
  src/util/output_stream.cc
  src/util/yaml_util.cc
  src/util/median.cc
  src/util/normal_cdf.cc
)
target_include_directories(cradle_util PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CRADLE_GENERATED_INCLUDE_DIR}>)
target_link_libraries(cradle_util PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads)
target_compile_features(cradle_util PUBLIC cxx_std_17)
target_compile_options(cradle_util PRIVATE ${CRADLE_WARNINGS})
set_target_properties(cradle_util PROPERTIES ${CRADLE_HIDDEN_PROPERTIES} EXPORT_NAME util)

# libcradle is what a robot links into its control process: the model, the
# kinematics, the estimators and the file formats they read and write.
add_library(cradle_objects OBJECT
  src/model/kinematics.cc
  src/model/estimator_options.cc
  src/model/model.cc
  src/model/tactile_log.cc
  src/model/state_file.cc
  src/model/state.cc
  src/estimators/direct_estimator.cc
  src/estimators/chain_batch_estimator.cc
  src/estimators/chain_window_smoother.cc
  src/estimators/chain_direct_estimator.cc
  src/estimators/chain_log_estimator.cc
  src/model/chain_state_file.cc
  src/solver/block_tridiagonal.cc
  src/model/motion_prior.cc
  src/estimators/model_mixture.cc
  src/estimators/motion_prior_tuner.cc
  src/solver/solver_faults.cc
  src/solver/sample_start.cc
  src/solver/estimate_row.cc
  src/solver/consider_covariance.cc
  src/solver/gauss_newton.cc
  src/solver/incremental_smoother.cc
  src/solver/marginalization.cc
  src/solver/update_transaction.cc
  src/solver/chain_inputs.cc
  src/solver/chain.cc
  src/solver/chain_problem.cc
  src/estimators/window_estimator.cc
  src/model/time_unit.cc
  src/estimators/batch_estimator.cc
  src/estimators/log_estimator.cc
  src/model/chain_forces.cc
  src/model/contact_forces.cc
  src/model/slip_events.cc
  src/model/force_file.cc
)
target_link_libraries(cradle_objects PRIVATE cradle_util Ceres::ceres)
target_compile_options(cradle_objects PRIVATE ${CRADLE_WARNINGS})
set_target_properties(cradle_objects PROPERTIES ${CRADLE_HIDDEN_PROPERTIES})
# The motion-prior tuner steps its filter banks in vector registers only
# where the compiler may compute both outcomes of an outlier test. No value
# changes: cradle never enables floating-point traps. Its AVX-512 copy of
# those loops gives the baseline's bits only without a * b + c contracted
# into one rounding (FMA; AVX2 alone has none).
set_source_files_properties(src/estimators/motion_prior_tuner.cc PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-fno-trapping-math;-ffp-contract=off>")

add_library(cradle $<TARGET_OBJECTS:cradle_objects>)
add_library(cradle::cradle ALIAS cradle)
target_include_directories(cradle PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CRADLE_GENERATED_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The public headers include Eigen only; the solver, its logging and the YAML
# parser stay inside the library.
target_link_libraries(cradle PUBLIC Eigen3::Eigen
  PRIVATE cradle_util Ceres::ceres yaml-cpp Threads::Threads)
target_compile_features(cradle PUBLIC cxx_std_17)

# libcradle_tools is what the estimators do not need: the simulator, the
# scenario files, the evaluation against a ground truth and the plots (which
# run gnuplot). It reads a scenario's model keys with libcradle's public
# parser and its simulation keys with the YAML helpers of cradle_util.
add_library(cradle_tools_objects OBJECT
  src/tools/scenario.cc
  src/tools/chain_simulator.cc
  src/tools/simulator.cc
  src/tools/ground_truth.cc
  src/tools/evaluation.cc
  src/tools/plot.cc
  src/tools/plot_contacts.cc
)
target_link_libraries(cradle_tools_objects PRIVATE cradle_util)
target_compile_options(cradle_tools_objects PRIVATE ${CRADLE_WARNINGS})
set_target_properties(cradle_tools_objects PROPERTIES ${CRADLE_HIDDEN_PROPERTIES})

add_library(cradle_tools $<TARGET_OBJECTS:cradle_tools_objects>)
add_library(cradle::tools ALIAS cradle_tools)
target_link_libraries(cradle_tools PUBLIC cradle::cradle PRIVATE cradle_util yaml-cpp)
# 0.x: every minor version may change the ABI.
set_target_properties(cradle cradle_tools PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  ${CRADLE_HIDDEN_PROPERTIES})
# The installed package names the tools target cradle::tools.
set_target_properties(cradle_tools PROPERTIES EXPORT_NAME tools)

# cradle/export.h and cradle/tools_export.h: CRADLE_EXPORT marks libcradle's
# API, CRADLE_TOOLS_EXPORT libcradle_tools'. Static libraries define
# CRADLE_STATIC_DEFINE (both headers' macros are then empty).
generate_export_header(cradle
  EXPORT_FILE_NAME ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/export.h
  EXPORT_MACRO_NAME CRADLE_EXPORT
  STATIC_DEFINE CRADLE_STATIC_DEFINE)
generate_export_header(cradle_tools
  EXPORT_FILE_NAME ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/tools_export.h
  EXPORT_MACRO_NAME CRADLE_TOOLS_EXPORT
  STATIC_DEFINE CRADLE_STATIC_DEFINE)
get_target_property(CRADLE_LIBRARY_TYPE cradle TYPE)
if(CRADLE_LIBRARY_TYPE STREQUAL "STATIC_LIBRARY")
  set(CRADLE_STATIC ON)
  target_compile_definitions(cradle_util PUBLIC CRADLE_STATIC_DEFINE)
  target_compile_definitions(cradle PUBLIC CRADLE_STATIC_DEFINE)
else()
  set(CRADLE_STATIC OFF)
  # What each object is compiled for (dllexport on Windows).
  target_compile_definitions(cradle_objects PRIVATE cradle_EXPORTS)
  target_compile_definitions(cradle_tools_objects PRIVATE cradle_tools_EXPORTS)
endif()

# The same objects as one static library, with the internal headers.
add_library(cradle_internal STATIC
  $<TARGET_OBJECTS:cradle_objects> $<TARGET_OBJECTS:cradle_tools_objects>)
target_link_libraries(cradle_internal PUBLIC cradle_util Ceres::ceres)
set_target_properties(cradle_internal PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(CRADLE_BUILD_TOOL)
  add_executable(cradle_tool src/cli/cradle_main.cc)
  set_target_properties(cradle_tool PROPERTIES OUTPUT_NAME cradle)
  target_link_libraries(cradle_tool PRIVATE cradle_internal CLI11::CLI11)
  target_compile_options(cradle_tool PRIVATE ${CRADLE_WARNINGS})
endif()

# The Python module (pybind11): `import cradle` with PYTHONPATH=<build>/python
# (or `pip install .`: setup.py builds this target alone, libraries static).
# It is built by default when pybind11, the Python headers and an interpreter
# with numpy are found. Python_EXECUTABLE chooses the interpreter; without it,
# the first python3 on PATH (then /usr/bin/python3) that imports numpy.
set(CRADLE_PYTHON_AVAILABLE OFF)
if(CRADLE_BUILD_PYTHON OR (NOT DEFINED CRADLE_BUILD_PYTHON AND CRADLE_IS_TOP_LEVEL))
  if(NOT DEFINED Python_EXECUTABLE)
    set(path_dirs "$ENV{PATH}")
    string(REPLACE ":" ";" path_dirs "${path_dirs}")
    foreach(dir IN LISTS path_dirs ITEMS /usr/bin)
      if(dir AND EXISTS "${dir}/python3")
        execute_process(COMMAND "${dir}/python3" -c "import numpy"
                        RESULT_VARIABLE has_numpy OUTPUT_QUIET ERROR_QUIET)
        if(has_numpy EQUAL 0)
          set(Python_EXECUTABLE "${dir}/python3" CACHE FILEPATH
              "The Python interpreter the module is built for and tested with")
          break()
        endif()
      endif()
    endforeach()
  endif()
  if(DEFINED Python_EXECUTABLE)
    find_package(Python 3 COMPONENTS Interpreter Development.Module)
    if(Python_FOUND)
      set(PYBIND11_FINDPYTHON ON)
      find_package(pybind11 2.6 CONFIG QUIET)
      if(pybind11_FOUND)
        set(CRADLE_PYTHON_AVAILABLE ON)
      endif()
    endif()
  endif()
endif()
# Not in sanitizer builds: the interpreter that would load the module is not
# instrumented.
if(CRADLE_IS_TOP_LEVEL AND CRADLE_PYTHON_AVAILABLE AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(CRADLE_PYTHON_DEFAULT ON)
else()
  set(CRADLE_PYTHON_DEFAULT OFF)
endif()
option(CRADLE_BUILD_PYTHON "Build the Python module (pybind11)" ${CRADLE_PYTHON_DEFAULT})
if(CRADLE_BUILD_PYTHON)
  if(NOT CRADLE_PYTHON_AVAILABLE)
    message(FATAL_ERROR "CRADLE_BUILD_PYTHON needs pybind11 (pybind11-dev), the Python headers "
                        "(python3-dev) and a python3 with numpy (python3-numpy); "
                        "Python_EXECUTABLE chooses the interpreter")
  endif()
  # The package `cradle` (src/python/cradle: __init__.py, the estimate_files
  # helpers, the type stubs) around the extension `cradle._cradle`, in
  # <build>/python/cradle: `import cradle` with PYTHONPATH=<build>/python.
  set(CRADLE_PYTHON_PACKAGE_FILES __init__.py __init__.pyi _archive.py py.typed)
  set(CRADLE_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/cradle)
  foreach(file IN LISTS CRADLE_PYTHON_PACKAGE_FILES)
    configure_file(src/python/cradle/${file} ${CRADLE_PYTHON_PACKAGE_DIR}/${file} COPYONLY)
  endforeach()
  pybind11_add_module(cradle_python MODULE NO_EXTRAS src/python/cradle_python.cc)
  set_target_properties(cradle_python PROPERTIES
    OUTPUT_NAME _cradle
    LIBRARY_OUTPUT_DIRECTORY ${CRADLE_PYTHON_PACKAGE_DIR})
  # With the internal headers: the output checks, the atomic writer,
  # FormatNumber.
  target_link_libraries(cradle_python PRIVATE cradle_internal)
  # The libraries' code is linked statically: its symbols stay inside the
  # extension.
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_link_options(cradle_python PRIVATE "LINKER:--exclude-libs,ALL")
  endif()
  target_compile_options(cradle_python PRIVATE ${CRADLE_WARNINGS})
  message(STATUS "cradle: Python module for ${Python_EXECUTABLE} (${Python_VERSION}) "
                 "in ${CRADLE_PYTHON_PACKAGE_DIR}")
endif()

if(CRADLE_INSTALL)
  include(CMakePackageConfigHelpers)
  set(CRADLE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/cradle)
  # Static, libcradle needs cradle_util's archive in the user's link too.
  set(CRADLE_INSTALLED_TARGETS cradle cradle_tools)
  if(CRADLE_STATIC)
    list(APPEND CRADLE_INSTALLED_TARGETS cradle_util)
  endif()
  install(TARGETS ${CRADLE_INSTALLED_TARGETS} EXPORT cradleTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  file(GLOB CRADLE_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/cradle/*.h)
  install(FILES ${CRADLE_PUBLIC_HEADERS} ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/version.h
                ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/export.h
                ${CRADLE_GENERATED_INCLUDE_DIR}/cradle/tools_export.h
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cradle)
  if(CRADLE_BUILD_TOOL)
    install(TARGETS cradle_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
  install(EXPORT cradleTargets NAMESPACE cradle:: DESTINATION ${CRADLE_CMAKE_DIR})
  # The Python package, where the prefix's python3 finds it: on Debian's
  # Python (it has the deb_system scheme) lib/python3/dist-packages, found by
  # /usr/bin/python3 from /usr and /usr/local; elsewhere the interpreter's
  # own platlib below the prefix (lib/python3.X/site-packages).
  if(CRADLE_BUILD_PYTHON)
    if(NOT DEFINED CRADLE_PYTHON_INSTALL_DIR)
      execute_process(
        COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print('lib/python3/dist-packages' if 'deb_system' in sysconfig.get_scheme_names() else sysconfig.get_path('platlib', 'posix_prefix', vars={'base': '', 'platbase': ''}).lstrip('/'))"
        OUTPUT_VARIABLE python_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE python_dir_code)
      if(NOT python_dir_code EQUAL 0 OR NOT python_dir)
        set(python_dir lib/python3/dist-packages)
      endif()
      set(CRADLE_PYTHON_INSTALL_DIR ${python_dir} CACHE STRING
          "Where `cmake --install` puts the Python package cradle, relative to the prefix")
    endif()
    install(TARGETS cradle_python LIBRARY DESTINATION ${CRADLE_PYTHON_INSTALL_DIR}/cradle)
    list(TRANSFORM CRADLE_PYTHON_PACKAGE_FILES PREPEND ${PROJECT_SOURCE_DIR}/src/python/cradle/
         OUTPUT_VARIABLE python_files)
    install(FILES ${python_files} DESTINATION ${CRADLE_PYTHON_INSTALL_DIR}/cradle)
  endif()
  configure_package_config_file(src/cradleConfig.cmake.in
    ${PROJECT_BINARY_DIR}/cradleConfig.cmake INSTALL_DESTINATION ${CRADLE_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/cradleConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/cradleConfig.cmake
                ${PROJECT_BINARY_DIR}/cradleConfigVersion.cmake
          DESTINATION ${CRADLE_CMAKE_DIR})
endif()

if(CRADLE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(CRADLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(CRADLE_IS_TOP_LEVEL AND CRADLE_BUILD_TOOL)
# The figures shown in the README: `cmake --build build --target readme_figures`
# regenerates data/figures/*.png from the bundled sample, with the gnuplot
# script and the hashes of its data (a test checks that these are what the
# current code hands gnuplot).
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
          --script-dir ${CRADLE_README_WORK}/gnuplot
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_SOURCE_DIR}/data/figures
  COMMAND ${CMAKE_COMMAND} -E copy ${CRADLE_README_WORK}/figures/links.png
          ${CRADLE_README_WORK}/figures/snapshots.png ${PROJECT_SOURCE_DIR}/data/figures/
  COMMAND ${CMAKE_COMMAND} -DSCRIPT_DIR=${CRADLE_README_WORK}/gnuplot
          -DOUT=${PROJECT_SOURCE_DIR}/data/figures -P ${PROJECT_SOURCE_DIR}/data/figures/record.cmake
  DEPENDS cradle_tool
  COMMENT "Regenerating the README figures in data/figures")
endif()
