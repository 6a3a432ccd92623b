#!/usr/bin/env bash
# Installs the Debian 12 packages rescueplan needs, only those missing. Idempotent and quiet when
# nothing is missing. Needs root (or sudo) only when something must be installed.
set -euo pipefail
packages=(
  cmake ninja-build g++ pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libspdlog-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  librsvg2-bin libssl-dev openssl
  libsqlite3-dev libhiredis-dev redis-server
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
