#!/usr/bin/env bash
# Takes the session-store figures of docs/performance.md ("Session stores"): for each store
# (memory, SQLite, Redis with one and with two replicas) and each scenario (base: 3 x 50 x 50;
# big: 8 x 1024 x 1024), rescueplan-store-bench's upload latency, first plan after an upload,
# warm per-Plan latency and plan throughput, all through loopback gRPC. It starts its own
# redis-server on a free loopback port (no persistence) and a SQLite file in a temporary folder,
# and removes both at the end. Run it on a quiet machine: it prints the load average before and
# after, and writes every raw result under build/bench/stores/. Bounded: fixed counts.
#
# Usage: scripts/bench_stores.sh     (builds build/release's rescueplan-store-bench if needed)
set -euo pipefail
cd "$(dirname "$0")/.."
B=build/release
OUT=build/bench/stores
mkdir -p "$OUT"
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$B" -j "$(nproc)" --target rescueplan-store-bench >/dev/null
BENCH=$B/bench/rescueplan-store-bench

TMP=$(mktemp -d /tmp/rescueplan-bench-stores-XXXXXX)
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
redis-server --bind 127.0.0.1 --port "$PORT" --save '' --appendonly no --dir "$TMP" \
  --daemonize no >"$TMP/redis.log" 2>&1 &
REDIS_PID=$!
cleanup() { kill "$REDIS_PID" 2>/dev/null || true; wait "$REDIS_PID" 2>/dev/null || true; rm -rf "$TMP"; }
trap cleanup EXIT
for _ in $(seq 50); do
  redis-cli -h 127.0.0.1 -p "$PORT" ping >/dev/null 2>&1 && break
  sleep 0.1
done

load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "bench_stores: start $(date -u +%H:%M:%S) UTC, load average $(load)"
run() {  # name, args...
  local name=$1; shift
  echo "== $name: $BENCH $*"
  "$BENCH" "$@" >"$OUT/$name.txt" 2>&1 || { cat "$OUT/$name.txt"; echo "bench_stores: $name failed"; exit 1; }
  sed 's/^/   /' "$OUT/$name.txt"
}
for scenario in base big; do
  if [ "$scenario" = base ]; then counts=(--uploads 50 --plans 300 --clients 4)
  else counts=(--uploads 5 --plans 20 --clients 2); fi
  run "memory_$scenario" --store memory --scenario "$scenario" "${counts[@]}"
  run "sqlite_$scenario" --store "sqlite:$TMP/$scenario.db" --scenario "$scenario" "${counts[@]}"
  redis-cli -h 127.0.0.1 -p "$PORT" flushall >/dev/null
  run "redis1_$scenario" --store "redis://127.0.0.1:$PORT" --replicas 1 --scenario "$scenario" \
    "${counts[@]}"
  redis-cli -h 127.0.0.1 -p "$PORT" flushall >/dev/null
  run "redis2_$scenario" --store "redis://127.0.0.1:$PORT" --replicas 2 --scenario "$scenario" \
    "${counts[@]}"
done
echo "bench_stores: end $(date -u +%H:%M:%S) UTC, load average $(load); raw results in $OUT/"
