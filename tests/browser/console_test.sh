#!/usr/bin/env bash
# CTest driver of console_test.mjs: makes sure Debian's chromium is there (installs it on demand
# when missing and we may: root or sudo), installs puppeteer-core from the committed
# package-lock.json into the build folder (npm ci, only when the lock changed), starts the real
# rescueplan-server on 127.0.0.1 with gRPC and HTTP on port 0 (ports read back from port files),
# runs the README's curl examples and the browser test, and stops everything it started, on
# failure too.
# Exit 77 (CTest: skipped) only outside CI when node, npm or chromium is missing and cannot be
# installed; in CI (CI=true) that is a failure.
# The console's speed figures come from console_bench.sh, run by hand, not from here.
# Usage: console_test.sh SERVER_BINARY SOURCE_DIR WORK_DIR
set -uo pipefail
server_bin=$1 src=$2 work=$3
mkdir -p "$work"

missing() {
  echo "$1"
  [ "${CI:-}" = "true" ] && exit 1
  exit 77
}
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 ||
  missing "SKIP: node and npm are needed for the browser test"
chromium_bin=$(command -v chromium || true)
if [ -z "$chromium_bin" ]; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo -n)
  echo "installing Debian's chromium for the browser test"
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
    chromium >/dev/null 2>&1 || true
  chromium_bin=$(command -v chromium || true)
  [ -n "$chromium_bin" ] || missing "SKIP: chromium is not installed (apt-get install chromium)"
fi

node_dir=$work/node
mkdir -p "$node_dir"
if ! cmp -s "$src/tests/browser/package-lock.json" "$node_dir/package-lock.json" ||
   [ ! -f "$node_dir/node_modules/puppeteer-core/package.json" ]; then
  cp "$src/tests/browser/package.json" "$src/tests/browser/package-lock.json" "$node_dir/"
  (cd "$node_dir" && PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error) ||
    { echo "npm ci failed"; exit 1; }
fi
# Next to its node_modules, so the ES module import finds puppeteer-core.
cp "$src/tests/browser/console_test.mjs" "$node_dir/"

log=$work/server.log
shots="console.png zoomed.png stale.png warning.png"
for f in $shots; do rm -f "$work/$f"; done
rm -f "$work/port" "$work/http_port"
"$server_bin" --listen 127.0.0.1:0 --port-file "$work/port" --http-listen 127.0.0.1:0 \
  --http-port-file "$work/http_port" --log-level info >"$log" 2>&1 &
server_pid=$!
test_pid=
cleanup() {
  # The test runs in its own process group, so Chromium goes with it.
  [ -n "$test_pid" ] && kill -KILL -- "-$test_pid" 2>/dev/null
  kill -KILL "$server_pid" 2>/dev/null
}
trap cleanup EXIT
for _ in $(seq 1 600); do
  [ -s "$work/port" ] && [ -s "$work/http_port" ] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "server exited early:"; cat "$log"; exit 1; }
  sleep 0.05
done
[ -s "$work/http_port" ] || { echo "no HTTP port file after 30 s"; cat "$log"; exit 1; }
http_port=$(cat "$work/http_port")
grep -q "console: http://127.0.0.1:$http_port/" "$log" ||
  { echo "no log line naming the console URL"; cat "$log"; exit 1; }

# The README's curl examples (section "http"), verbatim but for the port.
readme_rc=0
if command -v curl >/dev/null 2>&1 && command -v jq >/dev/null 2>&1; then
  script=$(awk '/<!-- BEGIN section:http/,/<!-- END section:http/' "$src/README.md" |
    awk '/<!-- http-example -->/{want=1; next} want && /^```sh/{inblock=1; next}
         inblock && /^```/{inblock=0; want=0; next} inblock{print}' |
    sed "s/127\.0\.0\.1:8080/127.0.0.1:$http_port/g")
  [ -n "$script" ] || { echo "README has no http-example block"; exit 1; }
  (set -eo pipefail; eval "$script") >"$work/readme_http.out" 2>&1 || readme_rc=$?
  if [ $readme_rc -eq 0 ] && grep -q '"planningPath"' "$work/readme_http.out"; then
    echo "README curl examples: OK"
  else
    echo "README curl examples failed ($readme_rc):"; cat "$work/readme_http.out"; readme_rc=1
  fi
else
  missing "SKIP: curl and jq are needed for the README's HTTP examples"
fi

setsid timeout -k 5 200 node "$node_dir/console_test.mjs" "http://127.0.0.1:$http_port/" "$src" \
  "$work" "$chromium_bin" &
test_pid=$!
wait "$test_pid"
test_rc=$?
test_pid=

kill -TERM "$server_pid"
wait "$server_pid"
server_rc=$?
trap - EXIT
[ $server_rc -eq 0 ] || { echo "server exit code $server_rc after SIGTERM"; cat "$log"; exit 1; }
[ $readme_rc -eq 0 ] || exit 1
[ $test_rc -eq 0 ] || { echo "browser test failed ($test_rc); server log:"; cat "$log"; exit 1; }
for f in $shots; do [ -s "$work/$f" ] || { echo "no screenshot $f"; exit 1; }; done
echo "OK (screenshots: $work/{${shots// /,}})"
