#!/usr/bin/env bash
# The README's test command, and what CI runs (.ci/run): installs what is missing, checks the
# formatting (scripts/format.sh --check) and the include graph (scripts/check_includes.py),
# builds with warnings as errors, and runs every test, first in a Release build, then again
# under AddressSanitizer + UndefinedBehaviorSanitizer, then the threaded tests (store, pool,
# concurrent plans) under ThreadSanitizer, then every libFuzzer target for a bounded time
# (scripts/fuzz.sh, clang-14; RESCUEPLAN_FUZZ_SECONDS each).
# The container smoke test (docker/ci-smoke.sh) runs when CI=true or RESCUEPLAN_DOCKER_TEST=1:
# it starts its own Docker daemon, which is too invasive to do on a developer's machine by default.
#
#   scripts/test.sh           everything above (CI)
#   scripts/test.sh --quick   the everyday loop: the checks, the Release build and the unit,
#                             service and end-to-end tests; no sanitizers, fuzzing, container,
#                             slow sweep, load or browser test (a few minutes after a warm build)
# At the end it prints how long each stage took.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
quick=0
case "${1:-}" in
  --quick) quick=1 ;;
  "") ;;
  -h | --help) sed -n '2,16p' "$0"; exit 0 ;;
  *) echo "test.sh: unknown argument '$1' (try --quick or --help)" >&2; exit 2 ;;
esac

bash scripts/setup.sh --tests

# Stage names and their seconds, printed by summary() when the run ends (passed or not).
stage_names=() stage_secs=() stage_start=$SECONDS
step() {
  close_stage
  stage_names+=("$1") stage_start=$SECONDS
  printf '\n== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"
}
close_stage() {
  [ ${#stage_names[@]} -eq ${#stage_secs[@]} ] || stage_secs+=($((SECONDS - stage_start)))
}
summary() {
  local rc=$? i
  close_stage
  printf '\n== stage times (s)\n'
  for i in "${!stage_names[@]}"; do printf '%6d  %s\n' "${stage_secs[$i]}" "${stage_names[$i]}"; done
  printf '%6d  in all\n' "$SECONDS"
  exit "$rc"
}
trap summary EXIT

step "format check (clang-format-14, .clang-format)"
bash scripts/format.sh --check
step "include graph (no loops, layers point one way)"
python3 scripts/check_includes.py
step "citations (docs/algorithms.md sections, never an issue number)"
# The contract a reader can open is docs/algorithms.md; issue trackers are not in the repository.
if git grep -nIE '\b[Ii]ssues? #?[0-9]+\b|\bSPEC [0-9]' -- . ':!tests/data'; then
  echo "test.sh: cite docs/algorithms.md (algorithms.md §n) or say what was meant, not an issue" >&2
  exit 1
fi

step "release build"
# Warnings are errors on the project's own code (-Wall -Wextra -Wpedantic -Wshadow).
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DRESCUEPLAN_WERROR=ON >/dev/null
cmake --build build/release -j "$jobs"
step "release tests"
if [ "$quick" = 1 ]; then
  ctest --test-dir build/release --output-on-failure -j "$jobs" -LE 'slow|load|browser'
  close_stage
  printf '\n== quick loop passed (the full run adds the slow, load and browser tests, sanitizers,\n'
  printf '   fuzzing and, in CI, the container)\n'
  exit 0
fi
ctest --test-dir build/release --output-on-failure -j "$jobs"

step "sanitizer build (ASan + UBSan)"
# -O1 -g1: the optimisation level the sanitizers' docs suggest, and a much shorter compile than
# -O2 -g with CI's two cores.
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRESCUEPLAN_SANITIZE=ON \
  -DRESCUEPLAN_WERROR=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DRESCUEPLAN_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j "$jobs"
step "sanitizer tests"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  RESCUEPLAN_SANITIZED=1 ctest --test-dir build/asan --output-on-failure -j "$jobs"

step "ThreadSanitizer build (server and core concurrency tests only)"
# Debian's gRPC and absl are not built with TSan: tests/tsan.supp names the races reported
# inside them (never in project code), each with the reason it is a false report.
cmake -S . -B build/tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRESCUEPLAN_TSAN=ON \
  -DRESCUEPLAN_WERROR=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DRESCUEPLAN_BUILD_BENCH=OFF >/dev/null
cmake --build build/tsan -j "$jobs" --target rescueplan_tsan_tests
step "ThreadSanitizer tests"
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$(pwd)/tests/tsan.supp" \
  RESCUEPLAN_SANITIZED=1 ctest --test-dir build/tsan --output-on-failure -j "$jobs"

step "fuzzing (libFuzzer, ${RESCUEPLAN_FUZZ_SECONDS:-60} s per target)"
bash scripts/fuzz.sh

if [ "${CI:-}" = "true" ] || [ "${RESCUEPLAN_DOCKER_TEST:-}" = "1" ]; then
  if [ -f docker/ci-smoke.sh ]; then
    step "container smoke test"
    bash docker/ci-smoke.sh
  fi
else
  echo "container smoke test skipped (set RESCUEPLAN_DOCKER_TEST=1 to run it; CI always does)"
fi
close_stage
printf '\n== all tests passed\n'
