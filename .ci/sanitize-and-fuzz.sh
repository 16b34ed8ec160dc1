#!/usr/bin/env bash
# CI: the library, tool and tests built with AddressSanitizer and
# UndefinedBehaviorSanitizer (clang) and tested, then a short libFuzzer run of
# each fuzz target from its committed corpus. FUZZ_SECONDS sets the run
# length per target (default 60). A crash fails the job and names the file
# to add to tests/fuzz/corpus/<target>/ as a regression test.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
bash .ci/install-deps.sh clang libclang-rt-14-dev

build=build-sanitize
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
flags+=" -fsanitize=fuzzer-no-link"
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$flags" -DCRADLE_BUILD_BENCHMARKS=OFF -DCRADLE_BUILD_FUZZERS=ON > /dev/null
cmake --build "$build" -j2
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" --output-on-failure

for target in tactile_log model online; do
  work="$build/fuzz-run/$target"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/artifacts"
  cp tests/fuzz/corpus/"$target"/* "$work/corpus/"
  if ! "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
      -artifact_prefix="$work/artifacts/" -print_final_stats=1 "$work/corpus" > "$work/log.txt" 2>&1; then
    echo "fuzz_$target failed; the input is in $work/artifacts/ (add it to tests/fuzz/corpus/$target/):" >&2
    tail -n 60 "$work/log.txt" >&2
    exit 1
  fi
  echo "fuzz_$target: $(grep -h 'stat::number_of_executed_units' "$work/log.txt" | tr -s ' ') in ${seconds} s, no crash"
done
