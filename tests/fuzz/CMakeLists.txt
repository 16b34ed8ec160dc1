# libFuzzer targets (with -DCRADLE_BUILD_FUZZERS=ON and clang), and in every
# build the same entry points replayed over the committed corpus (seeds and
# any crasher found), as tests.
set(CRADLE_FUZZ_TARGETS tactile_log model online)
foreach(target ${CRADLE_FUZZ_TARGETS})
  add_executable(replay_${target} fuzz_${target}.cc replay_main.cc)
  target_link_libraries(replay_${target} PRIVATE cradle::cradle)
  target_compile_options(replay_${target} PRIVATE ${CRADLE_WARNINGS})
  file(GLOB corpus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}/*)
  add_test(NAME fuzz_corpus_${target} COMMAND replay_${target} ${corpus})
  if(CRADLE_BUILD_FUZZERS)
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE cradle::cradle)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
