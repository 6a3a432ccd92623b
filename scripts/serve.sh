#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, and starts rescueplan-server with
# its embedded defaults (in-memory sessions, gRPC on 127.0.0.1:50051, the HTTP API and browser
# console on 127.0.0.1:8080; RESCUEPLAN_HTTP_LISTEN= (empty) turns HTTP off). Extra arguments go to
# the server.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc 2>/dev/null || echo 2)" --target rescueplan-server rescueplan
exec build/release/server/rescueplan-server --http-listen "${RESCUEPLAN_HTTP_LISTEN-127.0.0.1:8080}" "$@"
