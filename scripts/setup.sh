#!/usr/bin/env bash
# Installs the Debian 12 packages rescueplan needs, only those missing, and the reflection e2e
# test's npm packages (pinned by tests/e2e/package-lock.json, `npm ci` into tests/e2e/node_modules
# when that lock file changed). Idempotent and quiet when nothing is missing. Needs root (or sudo)
# only when a Debian package must be installed.
set -euo pipefail
packages=(
  cmake ninja-build g++ pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libspdlog-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  libyaml-cpp-dev
  librsvg2-bin
  clang-14 libclang-rt-14-dev clang-format-14  # fuzzing (scripts/fuzz.sh), formatting
  libcpp-httplib-dev libssl-dev openssl
  libsqlite3-dev libhiredis-dev
)
# With --tests (scripts/test.sh), also what only the tests need: Debian's chromium for the
# browser test (tests/browser) and redis-server for the Redis store tests, so `scripts/serve.sh`
# stays a light install.
[ "${1:-}" = "--tests" ] && packages+=(chromium redis-server)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js for the reflection e2e test: Debian's nodejs and npm, unless a node and npm are there
# already (e.g. another distribution's nodejs, which bundles npm and conflicts with Debian's).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The npm packages, from the npm registry, exactly as locked; the stamp is a copy of the lock file.
e2e=$(cd "$(dirname "$0")/.." && pwd)/tests/e2e
if ! cmp -s "$e2e/package-lock.json" "$e2e/node_modules/.rescueplan-lock.json"; then
  echo "setup: npm ci in tests/e2e (reflection e2e test packages)" >&2
  (cd "$e2e" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null)
  cp "$e2e/package-lock.json" "$e2e/node_modules/.rescueplan-lock.json"
fi
