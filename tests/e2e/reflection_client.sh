#!/usr/bin/env bash
# CTest driver of reflection_client.mjs: finds (or installs) the two npm packages, starts the
# real rescueplan-server on 127.0.0.1:0, runs the Node client with the README's request bodies,
# then SIGTERMs the server and requires exit code 0. When grpcurl is on the PATH it also runs the
# README's grpcurl commands verbatim (port rewritten).
# Exit 77 (CTest: skipped) only when node or npm is missing outside CI; under CI=true that is a
# failure, since CI must run this test (scripts/setup.sh installs them).
# The npm packages are pinned by tests/e2e/package-lock.json: scripts/setup.sh installs them into
# tests/e2e/node_modules; without that, `npm ci` installs them into WORK_DIR here.
# Usage: reflection_client.sh SERVER_BINARY SOURCE_DIR WORK_DIR
set -uo pipefail
server_bin=$1 src=$2 work=$3

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  if [ "${CI:-}" = "true" ]; then
    echo "FAIL: node and npm are missing, and CI must run the reflection-client test" \
      "(scripts/setup.sh installs Debian's nodejs and npm)"
    exit 1
  fi
  echo "SKIP: node and npm are needed for the reflection-client test (not installed)"
  exit 77
fi
mkdir -p "$work"
# Complete when `npm ci` ran there for the current lock file (a copy of it is the stamp).
lock=$src/tests/e2e/package-lock.json
installed() { cmp -s "$lock" "$1/node_modules/.rescueplan-lock.json" &&
  [ -f "$1/node_modules/grpc-js-reflection-client/package.json" ] &&
  [ -f "$1/node_modules/@grpc/grpc-js/package.json" ]; }
node_dir=$src/tests/e2e
if ! installed "$node_dir"; then
  node_dir=$work
  if ! installed "$node_dir"; then
    cp "$src/tests/e2e/package.json" "$lock" "$work/"
    (cd "$work" && npm ci --ignore-scripts --no-audit --no-fund) || { echo "npm ci failed"; exit 1; }
    cp "$lock" "$work/node_modules/.rescueplan-lock.json"
  fi
fi

port_file=$work/port log=$work/server.log
rm -f "$port_file"
"$server_bin" --listen 127.0.0.1:0 --port-file "$port_file" >"$log" 2>&1 &
pid=$!
trap 'kill -KILL $pid 2>/dev/null' EXIT
for _ in $(seq 1 600); do
  [ -s "$port_file" ] && break
  kill -0 "$pid" 2>/dev/null || { echo "server exited early:"; cat "$log"; exit 1; }
  sleep 0.05
done
[ -s "$port_file" ] || { echo "no port file after 30 s"; cat "$log"; exit 1; }
port=$(cat "$port_file")

RESCUEPLAN_NODE_DIR="$node_dir" timeout 300 node "$src/tests/e2e/reflection_client.mjs" \
  "127.0.0.1:$port" "$src/README.md"
node_rc=$?

grpcurl_rc=0
if command -v grpcurl >/dev/null 2>&1 && command -v jq >/dev/null 2>&1; then
  # The README's shell blocks, in order, against this server.
  script=$(awk '/<!-- BEGIN section:api/,/<!-- END section:api/' "$src/README.md" |
    awk '/<!-- api-example:/{want=1; next} want && /^```sh/{inblock=1; next}
         inblock && /^```/{inblock=0; want=0; next} inblock{print}' |
    sed "s/127\.0\.0\.1:50051/127.0.0.1:$port/g")
  (set -e; eval "$script") >"$work/grpcurl.out" 2>&1 || grpcurl_rc=$?
  [ $grpcurl_rc -eq 0 ] && echo "README grpcurl commands: OK" ||
    { echo "README grpcurl commands failed:"; cat "$work/grpcurl.out"; }
else
  echo "grpcurl (or jq) not installed: README commands checked through the Node client only"
fi

kill -TERM "$pid"
wait "$pid"
server_rc=$?
trap - EXIT
grep -q "rescueplan-server listening on 127.0.0.1:$port" "$log" ||
  { echo "no start-up line with the bound address in the log"; cat "$log"; exit 1; }
[ $server_rc -eq 0 ] || { echo "server exit code $server_rc after SIGTERM"; cat "$log"; exit 1; }
[ $node_rc -eq 0 ] && [ $grpcurl_rc -eq 0 ] || { cat "$log"; exit 1; }
echo "OK"
