# rescueplan container image: the gRPC planning server and the command-line client.
#
#   docker build -f docker/Dockerfile -t rescueplan .          (context: the repository root)
#   docker run --rm -p 127.0.0.1:50051:50051 -v "$PWD/secrets:/etc/rescueplan:ro" rescueplan
#
# The server in the image is exposed (it listens on every interface), so it speaks TLS and needs
# a bearer token: mount a directory at /etc/rescueplan holding tls/server.pem, tls/server.key
# (a certificate valid for 127.0.0.1, which the health check uses, and for the names clients
# use), tls/ca.pem (the CA that signed it, for the health check) and tokens.txt (lines
# `SHA256_HEX TENANT`; docs/deploy.md, "TLS and tokens"). Without them it refuses to start.
#
# Two stages so the image carries no compiler: "build" has Debian 12's -dev packages and compiles
# the two binaries; the runtime stage is debian:bookworm-slim with only the shared libraries they
# load. Only plain Dockerfile syntax (no "# syntax=" line), so Debian's Docker 20.10 builds it with
# or without BuildKit and with no registry at hand once debian:bookworm{,-slim} exist locally
# (docker/ci-smoke.sh makes them with debootstrap).

FROM debian:bookworm AS build
ARG DEBIAN_FRONTEND=noninteractive
# The build dependencies of scripts/setup.sh minus the test, benchmark and rendering ones.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libeigen3-dev libspdlog-dev libcli11-dev libcpp-httplib-dev libyaml-cpp-dev \
      libssl-dev libsqlite3-dev libhiredis-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# Only what the two binaries are built from (tests, benchmarks and docs stay out, so editing
# them does not invalidate this layer).
COPY CMakeLists.txt ./
COPY core core
COPY proto proto
COPY api api
COPY server server
COPY client client
# Parallel compile jobs; the default is every CPU the build container sees.
ARG BUILD_JOBS=
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DRESCUEPLAN_BUILD_TESTS=OFF -DRESCUEPLAN_BUILD_BENCH=OFF >/dev/null \
 && cmake --build /build -j "${BUILD_JOBS:-$(nproc)}" --target rescueplan-server rescueplan rescueplan_protoset \
 && mkdir -p /out \
 && cp /build/proto/rescueplan.protoset /out/ \
 && strip --strip-unneeded -o /out/rescueplan-server /build/server/rescueplan-server \
 && strip --strip-unneeded -o /out/rescueplan /build/client/rescueplan

FROM debian:bookworm-slim
ARG DEBIAN_FRONTEND=noninteractive
# Runtime libraries of the binaries (libgrpc++1.51 brings libgrpc29, absl, c-ares, re2, ssl and
# zlib; libssl3 is OpenSSL for the token hashes and PEM checks; libspdlog1.10 brings libfmt9;
# libsqlite3-0 and libhiredis0.14 serve --store) and tini, a tiny init that forwards SIGTERM to
# the server and reaps zombies, so `docker stop` shuts it down gracefully even without
# `docker run --init`.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libspdlog1.10 libcpp-httplib0.11 libyaml-cpp0.7 \
      libssl3 libsqlite3-0 libhiredis0.14 tini \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log
COPY --from=build /out/rescueplan-server /out/rescueplan /usr/local/bin/
# The bundled scenarios (manifest + map files), for `rescueplan upload` inside the container and
# the compose smoke service.
COPY scenarios /usr/share/rescueplan/scenarios
# The API's descriptors with every comment, for `grpcurl -protoset ... describe` (reflection
# carries no comments).
COPY --from=build /out/rescueplan.protoset /usr/share/rescueplan/rescueplan.protoset
# Fail the build, not the first start, if a shared library is missing.
RUN if ldd /usr/local/bin/rescueplan-server /usr/local/bin/rescueplan | grep 'not found'; then \
      echo "missing runtime libraries (see above)" >&2; exit 1; fi \
 && groupadd --system --gid 10001 rescueplan \
 && useradd --system --uid 10001 --gid 10001 --home-dir /nonexistent --no-create-home \
      --shell /usr/sbin/nologin rescueplan

USER 10001:10001
WORKDIR /usr/share/rescueplan
# Every server flag has an environment variable (RESCUEPLAN_LISTEN for --listen,
# RESCUEPLAN_MAX_SESSIONS for --max-sessions, ...; `docker run IMAGE --help` lists them all).
# Inside the container the server listens on every interface: publish the port to choose who can
# reach it (e.g. -p 127.0.0.1:50051:50051). The health check reads the port from
# RESCUEPLAN_LISTEN, so change the port through that variable rather than the --listen flag.
# The HTTP API and console are off in the container unless RESCUEPLAN_HTTP_LISTEN is set (e.g.
# 0.0.0.0:8080, then publish that port too).
# TLS and tokens are on: the files come from the volume at /etc/rescueplan (see the top).
# RESCUEPLAN_TLS_CA_FILE is the client's: the health check below verifies the server with it.
ENV RESCUEPLAN_LISTEN=0.0.0.0:50051 \
    RESCUEPLAN_LOG_LEVEL=info \
    RESCUEPLAN_TLS_CERT_FILE=/etc/rescueplan/tls/server.pem \
    RESCUEPLAN_TLS_KEY_FILE=/etc/rescueplan/tls/server.key \
    RESCUEPLAN_AUTH_TOKENS_FILE=/etc/rescueplan/tokens.txt \
    RESCUEPLAN_TLS_CA_FILE=/etc/rescueplan/tls/ca.pem
EXPOSE 50051
# SERVING from grpc.health.v1 over loopback, through TLS (health needs no token). Docker 20.10 runs the first probe one interval after
# start, so the interval is short enough for `depends_on: service_healthy` to be quick.
HEALTHCHECK --interval=5s --timeout=4s --start-period=10s --retries=3 \
  CMD rescueplan health --timeout 3 --address "127.0.0.1:${RESCUEPLAN_LISTEN##*:}" || exit 1
# The server shuts down within --shutdown-grace-s (default 10 s) of SIGTERM: give `docker stop`
# more than that (docker stop -t 15; compose: stop_grace_period).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/bin/tini", "--", "rescueplan-server"]
CMD []
