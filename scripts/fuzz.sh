#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang-14 (ASan + UBSan) into build/fuzz and runs
# each for a bounded time on a copy of its committed seed corpus (tests/fuzz/corpus/<target>/).
# Any crash, sanitizer report, timeout (-timeout) or memory blow-up (-rss_limit_mb) fails the run;
# the input that did it is left in build/fuzz/artifacts/<target>/ and the log's tail is shown.
#
# Usage: scripts/fuzz.sh [--make-seeds] [TARGET...]     (default: every target)
#   --make-seeds  also rewrite the generated binary seeds (upload, convert) in the repo
# Environment:
#   RESCUEPLAN_FUZZ_SECONDS  seconds per target (default 60, the bound CI uses)
#   RESCUEPLAN_FUZZ_JOBS     targets run at once (default: nproc)
#   RESCUEPLAN_FUZZ_SEED     libFuzzer's -seed (default 1, so CI explores the same inputs on every
#                            run and a red run is reproducible; 0 = a new random seed, for
#                            exploring: `RESCUEPLAN_FUZZ_SEED=0 RESCUEPLAN_FUZZ_SECONDS=600 ...`)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BUILD=$ROOT/build/fuzz
SECONDS_EACH=${RESCUEPLAN_FUZZ_SECONDS:-60}
JOBS=${RESCUEPLAN_FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}
SEED=${RESCUEPLAN_FUZZ_SEED:-1}
ALL_TARGETS=(movingai_map movingai_scen ros_map manifest upload convert)

make_seeds=0
targets=()
for a in "$@"; do
  case "$a" in
    --make-seeds) make_seeds=1 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    *) targets+=("$a") ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=("${ALL_TARGETS[@]}")

command -v clang++-14 >/dev/null || { echo "fuzz: clang++-14 is missing (scripts/setup.sh)" >&2; exit 1; }
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
t0=$SECONDS
CC=clang-14 CXX=clang++-14 cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DRESCUEPLAN_FUZZ=ON -DRESCUEPLAN_BUILD_TESTS=OFF \
  -DRESCUEPLAN_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
build_targets=()
for t in "${targets[@]}"; do build_targets+=("rescueplan_fuzz_$t"); done
[ "$make_seeds" = 0 ] || build_targets+=(rescueplan_fuzz_make_seeds)
cmake --build "$BUILD" -j "$JOBS" --target "${build_targets[@]}"
echo "fuzz: built ${#targets[@]} targets in $((SECONDS - t0)) s"
if [ "$make_seeds" = 1 ]; then
  "$BUILD/tests/fuzz/rescueplan_fuzz_make_seeds" "$ROOT/tests/fuzz/corpus"
  echo "fuzz: rewrote the generated seeds under tests/fuzz/corpus/{upload,convert}"
fi

# Runs one target; its log goes to build/fuzz/logs/<target>.log.
run_one() {
  local t=$1 work=$BUILD/corpus/$1 art=$BUILD/artifacts/$1/ log=$BUILD/logs/$1.log
  mkdir -p "$work" "$art" "$BUILD/logs"
  # New inputs go to the build tree's copy; the committed seeds are read only.
  ASAN_OPTIONS=abort_on_error=1:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    timeout $((SECONDS_EACH + 120)) "$BUILD/tests/fuzz/rescueplan_fuzz_$t" \
    -max_total_time="$SECONDS_EACH" -seed="$SEED" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$art" "$work" "$ROOT/tests/fuzz/corpus/$t" >"$log" 2>&1
}

t1=$SECONDS
pids=() names=()
failed=()
for t in "${targets[@]}"; do
  [ -d "tests/fuzz/corpus/$t" ] || { echo "fuzz: no seed corpus tests/fuzz/corpus/$t" >&2; exit 1; }
  run_one "$t" &
  pids+=($!) names+=("$t")
  # At most $JOBS at once: wait for the oldest before starting another.
  if [ ${#pids[@]} -ge "$JOBS" ]; then
    wait "${pids[0]}" || failed+=("${names[0]}")
    pids=("${pids[@]:1}") names=("${names[@]:1}")
  fi
done
for i in "${!pids[@]}"; do wait "${pids[$i]}" || failed+=("${names[$i]}"); done

for t in "${targets[@]}"; do
  log=$BUILD/logs/$t.log
  runs=$(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 || true)
  echo "fuzz: $t: ${runs} runs, ${cov:-no coverage line}"
done
if [ ${#failed[@]} -gt 0 ]; then
  for t in "${failed[@]}"; do
    echo "== fuzz target $t FAILED; crashing input in $BUILD/artifacts/$t/; log tail:"
    tail -n 60 "$BUILD/logs/$t.log" | sed 's/^/    | /'
  done
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets ran ${SECONDS_EACH} s each without a finding ($((SECONDS - t1)) s)"
