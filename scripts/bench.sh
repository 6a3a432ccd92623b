#!/usr/bin/env bash
# Takes the figures of docs/performance.md in one go on a Release build: A* and distance fields
# on the MovingAI maps, the fused search per expansion, the exact strategy's 16 fields, the
# hypothesis generator, the Plan RPC on scenarios/base, and `rescueplan scen --local` per map.
# Run it on a quiet machine (nothing else compiling): it prints the load average before and
# after, and writes every raw result under build/bench/. Bounded: each benchmark runs a fixed
# number of repetitions.
#
# Usage: scripts/bench.sh            (builds build/release if needed)
set -euo pipefail
cd "$(dirname "$0")/.."
B=build/release
OUT=build/bench
mkdir -p "$OUT"
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$B" -j "$(nproc)" --target astar_bench fused_bench exact_bench hypotheses_bench \
  rescueplan-service-bench rescueplan >/dev/null
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "bench: start $(date -u +%H:%M:%S) UTC, load average $(load)"
run() {  # name, command...
  local name=$1; shift
  echo "== $name: $*"
  "$@" >"$OUT/$name.txt" 2>&1 || { echo "bench: $name failed (see $OUT/$name.txt)"; exit 1; }
}
run astar "$B/bench/astar_bench" --benchmark_filter='AStar/sample|DistanceField' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
run fused "$B/bench/fused_bench" \
  --benchmark_filter='BM_AStar|BM_Fused/(1|8|32)$|BM_FusedIdentical/(1|32)$' \
  --benchmark_min_time=1 --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
run fields "$B/bench/exact_bench" --benchmark_filter='BM_Exact(Fields|Whole)/1024/16' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
# The same with freed memory kept in glibc's arenas: trim threshold 512 MiB (above the 128 MB the
# plan frees) and mmap threshold 32 MiB, as KeepFreedMemory sets them (core/allocator.h; the CLI
# keeps 1 GiB, the server keeps glibc's defaults); the core bench leaves them alone.
run fields_kept env GLIBC_TUNABLES=glibc.malloc.trim_threshold=536870912:glibc.malloc.mmap_threshold=33554432 \
  "$B/bench/exact_bench" --benchmark_filter='BM_Exact(Fields|Whole)/1024/16' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
for c in 'BM_Objects/1000/8$' 'BM_PerCell/1000/8$'; do
  run "hypotheses_${c//[^A-Za-z0-9]/_}" "$B/bench/hypotheses_bench" --benchmark_filter="$c"
done
S=scenarios/base
run service_fused "$B/bench/rescueplan-service-bench" --plans 300 --weights 0.4,0.3,0.3 \
  "$S/map1.map" "$S/map2.map" "$S/map3.map"
run service_full "$B/bench/rescueplan-service-bench" --plans 100 --baselines \
  --weights 0.4,0.3,0.3 "$S/map1.map" "$S/map2.map" "$S/map3.map"
for m in tests/data/movingai/*.map; do
  n=$(basename "$m" .map)
  run "scen_$n" bash -c "TIMEFORMAT='%R s wall, %U s user'; time $B/client/rescueplan scen --local --quiet '$m' '$m.scen'"
done
echo "bench: end $(date -u +%H:%M:%S) UTC, load average $(load); raw results in $OUT/"
