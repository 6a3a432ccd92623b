#!/usr/bin/env bash
# Runs console_bench.mjs (the console's speed figures; not a CTest test) against a fresh
# rescueplan-server on 127.0.0.1 (ports 0), with the puppeteer-core that console_test.sh installs.
# Usage: console_bench.sh SERVER_BINARY SOURCE_DIR WORK_DIR   (WORK_DIR as given to console_test.sh)
set -uo pipefail
server_bin=$1 src=$2 work=$3
node_dir=$work/node
[ -f "$node_dir/node_modules/puppeteer-core/package.json" ] ||
  { echo "run console_test.sh with the same WORK_DIR first (it installs puppeteer-core)"; exit 1; }
cp "$src/tests/browser/console_bench.mjs" "$node_dir/"
rm -f "$work/bench_port" "$work/bench_http_port"
"$server_bin" --listen 127.0.0.1:0 --port-file "$work/bench_port" --http-listen 127.0.0.1:0 \
  --http-port-file "$work/bench_http_port" --log-level warn >"$work/bench_server.log" 2>&1 &
server_pid=$!
trap 'kill -TERM "$server_pid" 2>/dev/null; wait "$server_pid" 2>/dev/null' EXIT
for _ in $(seq 1 600); do
  [ -s "$work/bench_http_port" ] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "server exited early"; cat "$work/bench_server.log"; exit 1; }
  sleep 0.05
done
timeout -k 5 260 node "$node_dir/console_bench.mjs" "http://127.0.0.1:$(cat "$work/bench_http_port")/" \
  "$(command -v chromium)" "$work"
