# rescueplan with docker-compose (v1 1.29, as Debian 12 ships it, or v2's `docker compose`).
#
#   docker build -f docker/Dockerfile -t rescueplan .    # from the repository root
#   docker-compose -f docker/compose.yaml up -d          # the server on 127.0.0.1:50051
#   docker-compose -f docker/compose.yaml --profile smoke up --exit-code-from smoke
#                                                        # + the one-shot smoke test
#
# The "scale" profile: two replicas sharing one Redis behind nginx (grpc_pass), on
# 127.0.0.1:${RESCUEPLAN_SCALE_PORT:-50052}. Build its two extra images first:
#   docker build -f docker/Dockerfile.scale --target redis -t rescueplan-redis docker
#   docker build -f docker/Dockerfile.scale --target balancer -t rescueplan-balancer docker
#   docker-compose -f docker/compose.yaml --profile scale up -d balancer
#   docker-compose -f docker/compose.yaml --profile scale up --exit-code-from scale-smoke scale-smoke
# Naming a service starts only it and what it depends on, so the single-node `server` stays out.
# The replicas and nginx use the same /etc/rescueplan files as `server` (TLS on every leg, the
# token checked by the replicas): the certificate must also name replica1, replica2 and balancer.
#
# Build the image with `docker build` first: compose v1 would build without BuildKit (or, with
# COMPOSE_DOCKER_CLI_BUILD=1, through whatever `docker` is first on PATH).
# Variables: RESCUEPLAN_IMAGE (default rescueplan:latest), RESCUEPLAN_PORT (host port on
# 127.0.0.1, default 50051; 0 picks a free one: `docker-compose port server 50051` tells which),
# RESCUEPLAN_SECRETS (host directory mounted read-only at /etc/rescueplan, default ./secrets next
# to this file: tls/server.pem, tls/server.key and tls/ca.pem for a certificate valid for
# `server` and 127.0.0.1, and tokens.txt; docs/deploy.md, "TLS and tokens", says how to make them), and for the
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

  # --- profile "scale": replicas sharing Redis behind a gRPC-aware balancer -----------------
  redis:
    image: ${RESCUEPLAN_REDIS_IMAGE:-rescueplan-redis:latest}
    profiles: ["scale"]
    build:
      context: .
      dockerfile: Dockerfile.scale
      target: redis
    volumes:
      - redis-data:/data
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  replica1:
    image: ${RESCUEPLAN_IMAGE:-rescueplan:latest}
    profiles: ["scale"]
    depends_on:
      redis:
        condition: service_healthy
    environment:
      RESCUEPLAN_LISTEN: 0.0.0.0:50051
      RESCUEPLAN_STORE: redis://redis:6379/0
      # TLS and tokens as `server` (the image's defaults): the files from the volume.
      RESCUEPLAN_TLS_CERT_FILE: /etc/rescueplan/tls/server.pem
      RESCUEPLAN_TLS_KEY_FILE: /etc/rescueplan/tls/server.key
      RESCUEPLAN_AUTH_TOKENS_FILE: /etc/rescueplan/tokens.txt
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    healthcheck: &replica_health
      test: ["CMD", "rescueplan", "health", "--address", "127.0.0.1:50051", "--timeout", "3"]
      interval: 2s
      timeout: 4s
      retries: 15
      start_period: 5s
    stop_grace_period: 15s
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  replica2:
    image: ${RESCUEPLAN_IMAGE:-rescueplan:latest}
    profiles: ["scale"]
    depends_on:
      redis:
        condition: service_healthy
    environment:
      RESCUEPLAN_LISTEN: 0.0.0.0:50051
      RESCUEPLAN_STORE: redis://redis:6379/0
      # TLS and tokens as `server` (the image's defaults): the files from the volume.
      RESCUEPLAN_TLS_CERT_FILE: /etc/rescueplan/tls/server.pem
      RESCUEPLAN_TLS_KEY_FILE: /etc/rescueplan/tls/server.key
      RESCUEPLAN_AUTH_TOKENS_FILE: /etc/rescueplan/tokens.txt
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    healthcheck: *replica_health
    stop_grace_period: 15s
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  balancer:
    image: ${RESCUEPLAN_BALANCER_IMAGE:-rescueplan-balancer:latest}
    profiles: ["scale"]
    build:
      context: .
      dockerfile: Dockerfile.scale
      target: balancer
    depends_on:
      replica1:
        condition: service_healthy
      replica2:
        condition: service_healthy
    environment:
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem  # For the health check's client.
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    ports:
      - "127.0.0.1:${RESCUEPLAN_SCALE_PORT:-50052}:50051"
    tmpfs: [/tmp]
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  # One-shot check of the scale profile: uploads through replica1, plans through replica2 (they
  # share Redis), then plans several times through the balancer (round robin over both).
  scale-smoke:
    image: ${RESCUEPLAN_IMAGE:-rescueplan:latest}
    profiles: ["scale"]
    depends_on:
      balancer:
        condition: service_healthy
    environment:
      RESCUEPLAN_TLS_CA_FILE: /etc/rescueplan/tls/ca.pem
      RESCUEPLAN_TOKEN: ${RESCUEPLAN_TOKEN:-}
    volumes:
      - "${RESCUEPLAN_SECRETS:-./secrets}:/etc/rescueplan:ro"
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        cd /usr/share/rescueplan/scenarios/base
        rescueplan health --address balancer:50051 --timeout 10
        session=$$(rescueplan upload --address replica1:50051 --manifest manifest.json --no-progress --timeout 30)
        echo "scale-smoke: uploaded scenarios/base through replica1 into session $$session"
        rescueplan plan --address replica2:50051 --session "$$session" --start 44,4 --goal 5,48 --timeout 60
        echo "scale-smoke: planned through replica2"
        for i in 1 2 3 4; do
          rescueplan plan --address balancer:50051 --session "$$session" --start 44,4 --goal 5,48 --timeout 60 >/dev/null
        done
        echo "scale-smoke: 4 plans through the balancer ok"
    tmpfs: [/tmp]
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: "no"

volumes:
  redis-data:
