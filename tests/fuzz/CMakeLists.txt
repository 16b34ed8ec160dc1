# libFuzzer targets (with -DCRADLE_BUILD_FUZZERS=ON and clang), and in every
# build the same entry points replayed over the committed corpus (seeds and
# any crasher found), as tests.
set(CRADLE_FUZZ_TARGETS tactile_log model online)
# The model target also loads scenarios and simulates them (libcradle_tools);
# the log reader and the online estimator are libcradle's alone.
set(CRADLE_FUZZ_LIBRARY_tactile_log cradle::cradle)
set(CRADLE_FUZZ_LIBRARY_model cradle::tools)
set(CRADLE_FUZZ_LIBRARY_online cradle::cradle)
foreach(target ${CRADLE_FUZZ_TARGETS})
  add_executable(replay_${target} fuzz_${target}.cc replay_main.cc)
  target_link_libraries(replay_${target} PRIVATE ${CRADLE_FUZZ_LIBRARY_${target}})
  target_compile_options(replay_${target} PRIVATE ${CRADLE_WARNINGS})
  file(GLOB corpus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}/*)
  add_test(NAME fuzz_corpus_${target} COMMAND replay_${target} ${corpus})
  if(CRADLE_BUILD_FUZZERS)
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE ${CRADLE_FUZZ_LIBRARY_${target}})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
