#!/usr/bin/env bash
# The README's test command, and what CI runs: installs what is missing, builds, and runs every
# test, first in a Release build, then again under AddressSanitizer + UndefinedBehaviorSanitizer.
# Not yet in this command (issue 10): the ThreadSanitizer build (cmake -DRESCUEPLAN_TSAN=ON,
# target rescueplan_tsan_tests) and the libFuzzer targets (scripts/fuzz.sh); both exist and run
# by hand, and join this command once they are verified on the merged tree within CI's time.
# The container smoke test (docker/ci-smoke.sh) runs when CI=true or RESCUEPLAN_DOCKER_TEST=1:
# it starts its own Docker daemon, which is too invasive to do on a developer's machine by default.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)

bash scripts/setup.sh --tests

step() { printf '\n== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

step "release build"
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$jobs"
step "release tests"
ctest --test-dir build/release --output-on-failure -j "$jobs"

step "sanitizer build (ASan + UBSan)"
# -O1 -g1: the optimisation level the sanitizers' docs suggest, and a much shorter compile than
# -O2 -g with CI's two cores.
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRESCUEPLAN_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DRESCUEPLAN_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j "$jobs"
step "sanitizer tests"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  RESCUEPLAN_SANITIZED=1 ctest --test-dir build/asan --output-on-failure -j "$jobs"

if [ "${CI:-}" = "true" ] || [ "${RESCUEPLAN_DOCKER_TEST:-}" = "1" ]; then
  if [ -f docker/ci-smoke.sh ]; then
    step "container smoke test"
    bash docker/ci-smoke.sh
  fi
else
  echo "container smoke test skipped (set RESCUEPLAN_DOCKER_TEST=1 to run it; CI always does)"
fi
step "all tests passed"
