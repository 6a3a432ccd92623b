# rescueplan with docker-compose (v1 1.29, as Debian 12 ships it, or v2's `docker compose`).
#
#   docker build -f docker/Dockerfile -t rescueplan .    # from the repository root
#   docker-compose -f docker/compose.yaml up -d          # the server on 127.0.0.1:50051
#   docker-compose -f docker/compose.yaml --profile smoke up --exit-code-from smoke
#                                                        # + the one-shot smoke test
#
# Build the image with `docker build` first: compose v1 would build without BuildKit (or, with
# COMPOSE_DOCKER_CLI_BUILD=1, through whatever `docker` is first on PATH).
# Variables: RESCUEPLAN_IMAGE (default rescueplan:latest), RESCUEPLAN_PORT (host port on
# 127.0.0.1, default 50051; 0 picks a free one: `docker-compose port server 50051` tells which),
# RESCUEPLAN_SECRETS (host directory mounted read-only at /etc/rescueplan, default ./secrets next
# to this file: tls/server.pem, tls/server.key and tls/ca.pem for a certificate valid for
# `server` and 127.0.0.1, and tokens.txt; README "Security" says how to make them), and for the
# smoke profile RESCUEPLAN_TOKEN (a token whose hash is in tokens.txt).

services:
  server:
    image: ${RESCUEPLAN_IMAGE:-rescueplan:latest}
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      # Every flag of rescueplan-server has a variable; these are examples with their defaults.
      RESCUEPLAN_LISTEN: 0.0.0.0:50051
      RESCUEPLAN_LOG_LEVEL: info
      RESCUEPLAN_MAX_SESSIONS: "1000"
      RESCUEPLAN_SESSION_TTL_S: "3600"
      # TLS and tokens (the image's defaults, spelled out): the server refuses to listen on
      # 0.0.0.0 without them.
      RESCUEPLAN_TLS_CERT_FILE: /etc/rescueplan/tls/server.pem
      RESCUEPLAN_TLS_KEY_FILE: /etc/rescueplan/tls/server.key
      RESCUEPLAN_AUTH_TOKENS_FILE: /etc/rescueplan/tokens.txt
      # The health check's client verifies the server with this CA.
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    ports:
      # Loopback only on the host; other containers of this project reach server:50051.
      - "127.0.0.1:${RESCUEPLAN_PORT:-50051}:50051"
    healthcheck:
      test: ["CMD", "rescueplan", "health", "--address", "127.0.0.1:50051", "--timeout", "3"]
      interval: 2s
      timeout: 4s
      retries: 15
      start_period: 5s
    # The server finishes in-flight calls within --shutdown-grace-s (10 s) of SIGTERM.
    stop_grace_period: 15s
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  # One-shot check: waits until the server is healthy, uploads the bundled base scenario through
  # the compose network and plans its query; its exit code is the test's result.
  smoke:
    image: ${RESCUEPLAN_IMAGE:-rescueplan:latest}
    profiles: ["smoke"]
    depends_on:
      server:
        condition: service_healthy
    environment:
      RESCUEPLAN_ADDRESS: server:50051
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem
      RESCUEPLAN_TOKEN: ${RESCUEPLAN_TOKEN:-}
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        cd /usr/share/rescueplan/scenarios/base
        rescueplan health --timeout 10
        # Without the token the service refuses (health above needs none).
        if env -u RESCUEPLAN_TOKEN rescueplan upload --manifest manifest.json --no-progress \
            --timeout 30 2>/tmp/refused.err; then
          echo "smoke: an upload without a token was accepted" >&2; exit 1
        fi
        grep -q UNAUTHENTICATED /tmp/refused.err
        echo "smoke: a call without the token was refused"
        session=$$(rescueplan upload --manifest manifest.json --no-progress --timeout 30)
        echo "smoke: uploaded scenarios/base into session $$session"
        # The manifest's query "base": the paper's start (45, 5) and goal (6, 49), 0-based.
        rescueplan plan --session "$$session" --start 44,4 --goal 5,48 --baselines --timeout 60
        echo "smoke: plan through server:50051 ok"
    # /tmp for the refused call's error output; the rest of the file system stays read-only.
    tmpfs: [/tmp]
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: "no"
