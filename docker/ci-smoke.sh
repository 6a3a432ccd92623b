#!/usr/bin/env bash
# Container smoke test, run by scripts/test.sh when CI=true (or RESCUEPLAN_DOCKER_TEST=1).
#
# Proves the image for real on a machine with no container engine and no registry:
#   1. installs Debian's docker.io (engine 20.10), docker-compose (v1) and debootstrap if missing;
#   2. starts a private dockerd (own data root, exec root, socket, bridge and config file);
#   3. makes debian:bookworm and debian:bookworm-slim from Debian's mirror with debootstrap
#      (the root file system tarballs are cached in build/docker-cache/ for re-runs);
#   4. builds docker/Dockerfile with BuildKit, reports the build time and the image size;
#   5. makes a CA, a server certificate (localhost, server, 127.0.0.1) and a token with openssl,
#      runs the image with them on 127.0.0.1:<ephemeral port>, waits for its HEALTHCHECK (TLS),
#      checks health, checks that a call without the token is refused (UNAUTHENTICATED) and a
#      plaintext call fails, uploads the smoke map set and plans through the mapped port with the
#      host-built client over TLS with the token, then stops it with SIGTERM and checks that it
#      exits 0 in time;
#   6. runs docker/compose.yaml's smoke profile: the server with its health check and a one-shot
#      smoke service that waits for service_healthy, uploads the bundled scenario and plans
#      through the compose network; the smoke service's exit code is the result;
#   7. runs the compose "scale" profile: Redis, two replicas sharing it, nginx (grpc_pass) in
#      front, and a one-shot scale-smoke service that uploads through one replica, plans through
#      the other and through the balancer; its exit code is the result;
#   8. always (trap on EXIT) tears down: containers, networks, images, the daemon (by PID), its
#      containerd and shims, its mounts, its bridges and iptables chains, its state directory.
# Every wait is bounded. Needs root (dockerd); re-runs itself under sudo when not root.
#
# Environment (all optional):
#   RESCUEPLAN_CLIENT        host client binary (default build/release/client/rescueplan; built
#                            there if missing)
#   RESCUEPLAN_DOCKER_CACHE  where the debootstrap tarballs are cached (default build/docker-cache)
#   RESCUEPLAN_DOCKER_REFRESH=1  ignore the cached tarballs and debootstrap again
#   RESCUEPLAN_DEBIAN_MIRROR mirror for debootstrap and the images (default: the one this machine's
#                            apt uses for bookworm, see apt_mirrors; without one the script stops)
#   RESCUEPLAN_DEBIAN_SECURITY_MIRROR  the same for bookworm-security
#
# `docker/ci-smoke.sh --print-mirrors` only prints the mirrors it would use (no root needed).
#   RESCUEPLAN_BUILD_JOBS    compile jobs inside the image build (default: nproc)
#   RESCUEPLAN_DOCKER_BUILD_TIMEOUT  seconds the image build may take (default 2400: a guard
#                            against hangs; a loaded 2-core machine took 1635 s)
#   RESCUEPLAN_DOCKER_ENGINE_ONLY=1  stop after the daemon and base images (tests this script)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

# The Debian mirrors this machine's apt uses: prints "main URI" and "security URI" lines, the first
# enabled `deb` entry whose suites name bookworm (bookworm-security for the second). Reads the
# one-line format (/etc/apt/sources.list, sources.list.d/*.list, options in [...] skipped) and the
# deb822 format (sources.list.d/*.sources, "Enabled: no" stanzas skipped), as apt does; other
# file names in sources.list.d are ignored, as apt ignores them. Prints nothing for one not found.
apt_mirrors() {
  local dir=${APT_SOURCES_DIR:-/etc/apt}
  local files=() f
  [ -f "$dir/sources.list" ] && files+=("$dir/sources.list")
  for f in "$dir"/sources.list.d/*.list "$dir"/sources.list.d/*.sources; do
    [ -f "$f" ] && files+=("$f")
  done
  [ ${#files[@]} -gt 0 ] || return 0
  awk '
    function emit(types, uris, suites, enabled,   n, i, u, s, t) {
      if (enabled == "no" || uris == "") return
      t = " " types " "
      if (index(t, " deb ") == 0) return
      split(uris, u, " ")
      n = split(suites, s, " ")
      for (i = 1; i <= n; i++) {
        if (s[i] == "bookworm" && main == "") main = u[1]
        if (s[i] == "bookworm-security" && security == "") security = u[1]
      }
    }
    function flush() { emit(types, uris, suites, enabled); types = uris = suites = enabled = "" }
    FNR == 1 { flush(); deb822 = FILENAME ~ /\.sources$/ }
    /^[ \t]*#/ { next }
    deb822 {
      if ($0 ~ /^[ \t]*$/) { flush(); next }
      line = $0; key = tolower(line); sub(/:.*/, "", key); sub(/^[^:]*:[ \t]*/, "", line)
      if (key == "types") types = line
      else if (key == "uris") uris = line
      else if (key == "suites") suites = line
      else if (key == "enabled") enabled = tolower(line)
      next
    }
    $1 == "deb" {
      i = 2
      if ($2 ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
      emit("deb", $(i), $(i + 1), "")
    }
    END {
      flush()
      if (main != "") print "main " main
      if (security != "") print "security " security
    }' "${files[@]}"
}
if [ "${1:-}" = "--print-mirrors" ]; then
  apt_mirrors
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then exec sudo -E bash "$0" "$@"; fi
  echo "ci-smoke: needs root to run dockerd (and sudo is not installed)" >&2
  exit 1
fi

START=$SECONDS
log() { printf '[ci-smoke %s +%3ds] %s\n' "$(date -u +%H:%M:%S)" "$((SECONDS - START))" "$*"; }
die() { log "FAIL: $*"; exit 1; }

# Timeouts, seconds. The image build is by far the longest step (compiling under load).
T_APT=600 T_DAEMON=60 T_DEBOOTSTRAP=900 T_BUILD=${RESCUEPLAN_DOCKER_BUILD_TIMEOUT:-2400} T_HEALTHY=90 T_RPC=60 T_STOP=30 \
  T_COMPOSE=300 T_CMD=120 T_SCALE_BUILD=600

DOCKER=/usr/bin/docker     # Debian's 20.10 client: its BuildKit needs no buildx plugin
COMPOSE=/usr/bin/docker-compose
DOCKERD=/usr/sbin/dockerd
IMAGE=rescueplan:latest
CONTAINER=rescueplan-ci-server
PROJECT=rescueplan-ci
APT_MIRRORS=$(apt_mirrors)
APT_MAIN=$(awk '$1 == "main" { print $2 }' <<<"$APT_MIRRORS")
APT_SECURITY=$(awk '$1 == "security" { print $2 }' <<<"$APT_MIRRORS")
MIRROR=${RESCUEPLAN_DEBIAN_MIRROR:-$APT_MAIN}
# No public host name is built in: the mirror is the machine's own, or the one the caller names.
[ -n "$MIRROR" ] || die "no bookworm mirror in this machine's apt sources (/etc/apt/sources.list, sources.list.d/*.list, *.sources): set RESCUEPLAN_DEBIAN_MIRROR"
SECURITY_MIRROR=${RESCUEPLAN_DEBIAN_SECURITY_MIRROR:-${APT_SECURITY:-${MIRROR%/debian}/debian-security}}
CACHE=${RESCUEPLAN_DOCKER_CACHE:-$ROOT/build/docker-cache}
CLIENT=${RESCUEPLAN_CLIENT:-$ROOT/build/release/client/rescueplan}
SMOKE_MANIFEST=$ROOT/docker/smoke/manifest.json

# ---------------------------------------------------------------------------------------------
# Teardown: runs on every exit, is safe to run at any point of the script, and never fails.
STATE=""            # private directory of this run's daemon
DOCKERD_PID=""
BRIDGE=""           # bridge this run created for the daemon's default network
BRIDGES_BEFORE=""
HAD_DOCKER_CHAINS=1 # whether iptables had DOCKER chains before (another engine): then keep them
IP_FORWARD_BEFORE=""
FORWARD_POLICY_BEFORE=""
COMPOSE_UP=0

daemon_alive() { [ -n "$DOCKERD_PID" ] && kill -0 "$DOCKERD_PID" 2>/dev/null; }

# Kills (by PID) every process whose command line names this run's state directory: the
# daemon's containerd and container shims if the daemon died without stopping them.
kill_state_processes() {
  local f pid found=0
  for f in $(grep -alF "$STATE" /proc/[0-9]*/cmdline 2>/dev/null); do
    pid=${f#/proc/}
    pid=${pid%/cmdline}
    [ "$pid" = "$$" ] && continue
    kill "-$1" "$pid" 2>/dev/null && found=1
  done
  return $((1 - found))
}

unmount_under() {
  local dir=$1 m
  awk -v d="$dir" '$2 == d || index($2, d "/") == 1 { print $2 }' /proc/mounts | sort -r |
    while read -r m; do umount "$m" 2>/dev/null || umount -l "$m" 2>/dev/null || true; done
}

cleanup_iptables() {
  command -v iptables >/dev/null 2>&1 || return 0
  local t rule chain pat args
  [ -n "$BRIDGE" ] || return 0
  pat="$BRIDGE|br-[0-9a-f]{12}|$SUBNET"
  for t in filter nat; do
    if [ "$HAD_DOCKER_CHAINS" = 0 ]; then
      # This run made the DOCKER chains: drop the jumps into them, then the chains themselves.
      iptables -t "$t" -S 2>/dev/null | grep -E '^-A ' | grep -vE '^-A DOCKER' |
        grep -E -- "-j DOCKER|$pat" | while read -r rule; do
          read -r -a args <<<"$rule"; args[0]=-D; iptables -t "$t" "${args[@]}" 2>/dev/null || true
        done
      for chain in DOCKER-USER DOCKER-ISOLATION-STAGE-1 DOCKER-ISOLATION-STAGE-2 DOCKER; do
        iptables -t "$t" -F "$chain" 2>/dev/null || true
      done
      for chain in DOCKER-USER DOCKER-ISOLATION-STAGE-1 DOCKER-ISOLATION-STAGE-2 DOCKER; do
        iptables -t "$t" -X "$chain" 2>/dev/null || true
      done
      # dockerd turned the FORWARD policy to DROP when it enabled forwarding.
      if [ "$t" = filter ] && [ -n "$FORWARD_POLICY_BEFORE" ]; then
        iptables -P FORWARD "$FORWARD_POLICY_BEFORE" 2>/dev/null || true
      fi
    else
      # Another engine owns the chains: remove only the rules naming this run's bridges.
      iptables -t "$t" -S 2>/dev/null | grep -E '^-A ' | grep -E -- "$pat" | while read -r rule; do
        read -r -a args <<<"$rule"; args[0]=-D; iptables -t "$t" "${args[@]}" 2>/dev/null || true
      done
    fi
  done
}

teardown() {
  local rc=$? i b ids
  set +e
  trap - EXIT INT TERM
  [ -n "$STATE" ] || exit "$rc"
  log "teardown (exit code so far: $rc)"
  if daemon_alive; then
    if [ "$COMPOSE_UP" = 1 ]; then
      timeout "$T_COMPOSE" "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile smoke \
        --profile scale down --volumes --remove-orphans --timeout 15 >/dev/null 2>&1
    fi
    ids=$(timeout "$T_CMD" "$DOCKER" ps -aq 2>/dev/null)
    [ -z "$ids" ] || timeout "$T_CMD" "$DOCKER" rm -f $ids >/dev/null 2>&1
    timeout "$T_CMD" "$DOCKER" network prune -f >/dev/null 2>&1
    # Images and build cache go with the data root below, faster than `docker rmi` one by one.
    log "containers and networks removed; stopping dockerd (pid $DOCKERD_PID)"
    kill -TERM "$DOCKERD_PID" 2>/dev/null
    for ((i = 0; i < 60; i++)); do daemon_alive || break; sleep 0.5; done
    if daemon_alive; then log "dockerd still running after 30 s: SIGKILL"; kill -KILL "$DOCKERD_PID"; fi
  fi
  wait "$DOCKERD_PID" 2>/dev/null
  # containerd and shims normally exit with the daemon; any left are this run's and go now.
  if kill_state_processes TERM; then
    sleep 2
    kill_state_processes KILL && sleep 1
  fi
  unmount_under "$STATE"
  log "daemon stopped, mounts under $STATE unmounted"
  # Bridges this run created: its own, and any compose network bridge left behind.
  for b in $(ip -o link show type bridge 2>/dev/null | awk -F': ' '{ print $2 }' | cut -d@ -f1); do
    case " $BRIDGES_BEFORE " in *" $b "*) continue ;; esac
    if [ "$b" = "$BRIDGE" ] || [[ $b =~ ^br-[0-9a-f]{12}$ ]]; then ip link delete "$b" 2>/dev/null; fi
  done
  cleanup_iptables
  log "bridges and iptables rules of this run removed; deleting $STATE"
  if [ -n "$IP_FORWARD_BEFORE" ] && [ "$(sysctl -n net.ipv4.ip_forward)" != "$IP_FORWARD_BEFORE" ]; then
    sysctl -qw net.ipv4.ip_forward="$IP_FORWARD_BEFORE"
  fi
  if awk -v d="$STATE" 'index($2, d) == 1 { found = 1 } END { exit !found }' /proc/mounts; then
    log "WARNING: mounts remain under $STATE; not deleting it"
  else
    rm -rf "$STATE"   # the data root: images, layers and build cache
  fi
  # Report what is left, so a failure to clean up is visible in the CI log.
  if kill -0 "$DOCKERD_PID" 2>/dev/null || kill_state_processes 0; then
    log "WARNING: a process of this run's daemon is still alive"; [ "$rc" -ne 0 ] || rc=1
  elif ip link show "$BRIDGE" >/dev/null 2>&1; then
    log "WARNING: bridge $BRIDGE is still there"; [ "$rc" -ne 0 ] || rc=1
  else
    log "teardown done: no daemon, container, mount or bridge of this run is left"
  fi
  if [ "$rc" -eq 0 ]; then log "PASS ($((SECONDS - START)) s in all)"; else log "FAILED (exit $rc)"; fi
  exit "$rc"
}
trap teardown EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Runs "$@" with a timeout, its output in a log file; shows the log's tail if it fails.
run_logged() {
  local secs=$1 logfile=$2
  shift 2
  local rc=0
  timeout "$secs" "$@" >"$logfile" 2>&1 || rc=$?
  [ "$rc" -ne 0 ] || return 0
  log "command failed (exit $rc; 124 means timed out after ${secs}s): $*"
  tail -n 60 "$logfile" | sed 's/^/    | /'
  return 1
}

# ---------------------------------------------------------------------------------------------
log "step 1: packages"
missing=()
for p in docker.io docker-compose debootstrap iptables openssl; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  timeout "$T_APT" apt-get update -qq
  timeout "$T_APT" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
[ -x "$DOCKER" ] && [ -x "$DOCKERD" ] && [ -x "$COMPOSE" ] || die "docker.io / docker-compose did not install"
log "$("$DOCKER" --version); $("$COMPOSE" --version)"

ENGINE_ONLY=${RESCUEPLAN_DOCKER_ENGINE_ONLY:-0}
[ -f "$SMOKE_MANIFEST" ] || die "no smoke manifest at $SMOKE_MANIFEST"

# ---------------------------------------------------------------------------------------------
log "step 2: private docker daemon"
STATE=$(mktemp -d /var/tmp/rescueplan-docker.XXXXXX)
SOCK=$STATE/docker.sock
mkdir -p "$STATE/data" "$STATE/exec" "$STATE/config"
# Our own (empty) daemon config: a host /etc/docker/daemon.json must not change this run.
echo '{}' >"$STATE/daemon.json"
# The client too: no credential helpers or contexts from ~/.docker.
export DOCKER_HOST=unix://$SOCK DOCKER_CONFIG=$STATE/config DOCKER_BUILDKIT=1
unset DOCKER_CONTEXT DOCKER_TLS_VERIFY DOCKER_CERT_PATH
export COMPOSE_INTERACTIVE_NO_CLI=1

# Our own bridge, on a private /16 no route of this host uses, so an engine already on the
# machine (docker0, 172.17/16) is left alone and teardown deletes exactly what this run made.
BRIDGES_BEFORE=$(ip -o link show type bridge 2>/dev/null | awk -F': ' '{ print $2 }' | cut -d@ -f1 | tr '\n' ' ')
routes=$(ip -4 route show table all 2>/dev/null; ip -4 addr show 2>/dev/null)
NET16=""
for cand in 172.29 172.30 172.28 10.229 10.231 192.168; do
  grep -qE "(^|[ /])${cand//./\\.}\\." <<<"$routes" || { NET16=$cand; break; }
done
[ -n "$NET16" ] || die "no free private /16 for the bridge"
SUBNET=$NET16.0.0/24
BRIDGE=rpci$((RANDOM % 90000 + 10000))
ip link add "$BRIDGE" type bridge
ip addr add "$NET16.0.1/24" dev "$BRIDGE"
ip link set "$BRIDGE" up
# Containers get the MTU of the host's uplink, or large TLS/HTTP replies stall inside builds.
uplink=$(ip -4 route show default 2>/dev/null | awk '{ for (i = 1; i < NF; i++) if ($i == "dev") { print $(i + 1); exit } }')
MTU=$(cat "/sys/class/net/${uplink:-lo}/mtu" 2>/dev/null || echo 1500)
[ "$MTU" -le 1500 ] || MTU=1500
iptables -t nat -S DOCKER >/dev/null 2>&1 || HAD_DOCKER_CHAINS=0
IP_FORWARD_BEFORE=$(sysctl -n net.ipv4.ip_forward)
FORWARD_POLICY_BEFORE=$(iptables -S FORWARD 2>/dev/null | awk '$1 == "-P" { print $3 }')

"$DOCKERD" --data-root "$STATE/data" --exec-root "$STATE/exec" -H "$DOCKER_HOST" \
  --pidfile "$STATE/dockerd.pid" --config-file "$STATE/daemon.json" \
  --bridge "$BRIDGE" --mtu "$MTU" --default-address-pool "base=$NET16.0.0/16,size=24" \
  --log-level warn >"$STATE/dockerd.log" 2>&1 &
DOCKERD_PID=$!
up=0
for ((i = 0; i < T_DAEMON * 2; i++)); do
  daemon_alive || { sed 's/^/    | /' "$STATE/dockerd.log" | tail -n 40; die "dockerd exited"; }
  if timeout 5 "$DOCKER" version >/dev/null 2>&1; then up=1; break; fi
  sleep 0.5
done
[ "$up" = 1 ] || { tail -n 40 "$STATE/dockerd.log"; die "dockerd did not answer within ${T_DAEMON}s"; }
log "dockerd $("$DOCKER" version -f '{{.Server.Version}}') up (pid $DOCKERD_PID, bridge $BRIDGE $SUBNET, mtu $MTU, state $STATE)"

# ---------------------------------------------------------------------------------------------
log "step 3: base images debian:bookworm and debian:bookworm-slim from $MIRROR (security: $SECURITY_MIRROR; this machine's apt sources: ${APT_MAIN:-none}, ${APT_SECURITY:-none})"
FULL_TAR=$CACHE/debian-bookworm-minbase.tar
SLIM_TAR=$CACHE/debian-bookworm-slim.tar
if [ "${RESCUEPLAN_DOCKER_REFRESH:-}" = 1 ] || [ ! -s "$FULL_TAR" ] || [ ! -s "$SLIM_TAR" ]; then
  t0=$SECONDS
  ROOTFS=$STATE/rootfs
  run_logged "$T_DEBOOTSTRAP" "$STATE/debootstrap.log" \
    debootstrap --variant=minbase bookworm "$ROOTFS" "$MIRROR" || die "debootstrap failed"
  unmount_under "$ROOTFS"
  log "debootstrap took $((SECONDS - t0)) s"
  # What Debian's own container images carry: deb822 sources with updates and security, apt
  # that keeps no caches or translations, and no service starting inside a build.
  rm -f "$ROOTFS/etc/apt/sources.list" "$ROOTFS/etc/hostname" "$ROOTFS/etc/resolv.conf"
  cat >"$ROOTFS/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $MIRROR
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $SECURITY_MIRROR
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  cat >"$ROOTFS/etc/apt/apt.conf.d/docker-clean" <<'EOF'
// Container image: keep no downloaded packages or binary caches in the layers.
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
  printf 'Acquire::Languages "none";\n' >"$ROOTFS/etc/apt/apt.conf.d/docker-no-languages"
  printf 'Acquire::GzipIndexes "true";\n' >"$ROOTFS/etc/apt/apt.conf.d/docker-gzip-indexes"
  # dpkg without an fsync per file: a container layer is rebuilt, not repaired, after a crash.
  printf 'force-unsafe-io\n' >"$ROOTFS/etc/dpkg/dpkg.cfg.d/docker-apt-speedup"
  printf '#!/bin/sh\n# No daemons start inside an image build.\nexit 101\n' >"$ROOTFS/usr/sbin/policy-rc.d"
  chmod 755 "$ROOTFS/usr/sbin/policy-rc.d"
  mkdir -p "$CACHE"
  excludes=(--exclude='./var/cache/apt/archives/*.deb' --exclude='./var/lib/apt/lists/*'
    --exclude='./var/log/*' --exclude='./dev/*' --exclude='./proc/*' --exclude='./sys/*'
    --exclude='./run/*' --exclude='./tmp/*')
  tar -C "$ROOTFS" --numeric-owner "${excludes[@]}" -cf "$FULL_TAR.tmp" . && mv "$FULL_TAR.tmp" "$FULL_TAR"
  # The slim variant, as Debian's bookworm-slim: no documentation, manuals or translations, now
  # or from packages installed later (dpkg path excludes).
  cat >"$ROOTFS/etc/dpkg/dpkg.cfg.d/docker-slim" <<'EOF'
# Slim container image: drop documentation, manual pages and translations.
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
EOF
  find "$ROOTFS/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  find "$ROOTFS/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "$ROOTFS"/usr/share/{man,info,groff,lintian}/*
  find "$ROOTFS/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} +
  tar -C "$ROOTFS" --numeric-owner "${excludes[@]}" -cf "$SLIM_TAR.tmp" . && mv "$SLIM_TAR.tmp" "$SLIM_TAR"
  rm -rf "$ROOTFS"
else
  log "using cached root file systems in $CACHE (RESCUEPLAN_DOCKER_REFRESH=1 to remake)"
fi
timeout "$T_CMD" "$DOCKER" import -c 'CMD ["bash"]' "$FULL_TAR" debian:bookworm >/dev/null
timeout "$T_CMD" "$DOCKER" import -c 'CMD ["bash"]' "$SLIM_TAR" debian:bookworm-slim >/dev/null
log "imported: $("$DOCKER" images --format '{{.Repository}}:{{.Tag}} {{.Size}}' debian | tr '\n' ' ')"
if [ "$ENGINE_ONLY" = 1 ]; then
  # A one-line build proves BuildKit, the local base image and the network to the mirror.
  printf 'FROM debian:bookworm-slim\nRUN apt-get update && apt-get install -y --no-install-recommends tini\n' >"$STATE/Dockerfile.engine"
  timeout "$T_BUILD" "$DOCKER" build --progress=plain -t engine-check -f "$STATE/Dockerfile.engine" "$STATE/config" \
    >"$STATE/build.log" 2>&1 || { tail -n 40 "$STATE/build.log"; die "engine check build failed"; }
  timeout "$T_CMD" "$DOCKER" run --rm --init engine-check tini --version
  log "engine only: done"
  exit 0
fi

# ---------------------------------------------------------------------------------------------
log "step 4: docker build (BuildKit) of docker/Dockerfile"
t0=$SECONDS
build_args=()
[ -z "${RESCUEPLAN_BUILD_JOBS:-}" ] || build_args+=(--build-arg "BUILD_JOBS=$RESCUEPLAN_BUILD_JOBS")
if ! timeout "$T_BUILD" "$DOCKER" build --progress=plain "${build_args[@]}" -f docker/Dockerfile \
    -t "$IMAGE" . >"$STATE/build.log" 2>&1; then
  tail -n 80 "$STATE/build.log" | sed 's/^/    | /'
  die "image build failed (or timed out after ${T_BUILD}s)"
fi
BUILD_S=$((SECONDS - t0))
# One line per build step and its duration (BuildKit repeats a step's header while it runs).
grep -E '^#[0-9]+ (\[|DONE|CACHED)|transferring context' "$STATE/build.log" | awk '!seen[$0]++' |
  cut -c1-140 | sed 's/^/    | /' | tail -n 40
size=$("$DOCKER" image inspect -f '{{.Size}}' "$IMAGE")
user=$("$DOCKER" image inspect -f '{{.Config.User}}' "$IMAGE")
log "built $IMAGE in ${BUILD_S}s: $((size / 1000000)) MB ($size bytes), user $user"
uid=$(timeout "$T_CMD" "$DOCKER" run --rm --entrypoint id "$IMAGE" -u)
[ "$uid" != 0 ] || die "the image runs as root"
timeout "$T_CMD" "$DOCKER" run --rm "$IMAGE" --help >/dev/null || die "rescueplan-server --help failed in the image"

# ---------------------------------------------------------------------------------------------
log "step 5: run the image on 127.0.0.1 and use it from the host"
# scripts/test.sh built the client already; build it if this script runs alone.
if [ ! -x "$CLIENT" ]; then
  log "building the host client ($CLIENT is missing)"
  cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build/release --target rescueplan
fi
[ -x "$CLIENT" ] || die "no client at $CLIENT"
# Health status of a container: healthy, unhealthy, starting, or exited.
health() {
  timeout 10 "$DOCKER" inspect -f '{{if .State.Running}}{{.State.Health.Status}}{{else}}exited{{end}}' "$1" 2>/dev/null || echo unknown
}
wait_healthy() {
  local name=$1 s i
  for ((i = 0; i < T_HEALTHY; i++)); do
    s=$(health "$name")
    case "$s" in
      healthy) return 0 ;;
      unhealthy | exited) break ;;
    esac
    sleep 1
  done
  log "container $name is $s after ${i}s; its log:"
  timeout 10 "$DOCKER" logs --tail 40 "$name" 2>&1 | sed 's/^/    | /'
  timeout 10 "$DOCKER" inspect -f '{{json .State.Health}}' "$name" 2>&1 | sed 's/^/    | /'
  return 1
}
# TLS material and a token, made now: a CA, a server certificate for the names the host client
# (127.0.0.1, localhost), the compose smoke service (server) and the scale profile (replica1,
# replica2, balancer) use, and tokens.txt with the
# token's SHA-256. The container runs as uid 10001, so the files are world-readable inside this
# run's private state directory (mode 0700 above them).
SECRETS=$STATE/secrets
mkdir -p "$SECRETS/tls"
chmod 700 "$STATE"
(
  cd "$SECRETS/tls"
  K=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
  openssl req -x509 "${K[@]}" -keyout ca.key -out ca.pem -days 2 -subj /CN=rescueplan-ci-ca
  openssl req "${K[@]}" -keyout server.key -out server.csr -subj /CN=server
  printf 'subjectAltName=DNS:server,DNS:replica1,DNS:replica2,DNS:balancer,DNS:localhost,IP:127.0.0.1\n' >san.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem \
    -days 2 -extfile san.ext
  rm -f ca.key server.csr san.ext ca.srl
) >"$STATE/openssl.log" 2>&1 || { sed 's/^/    | /' "$STATE/openssl.log"; die "openssl failed"; }
TOKEN=$(openssl rand -hex 24)
printf '# made by docker/ci-smoke.sh\n%s ci\n' "$(printf %s "$TOKEN" | sha256sum | cut -d' ' -f1)" \
  >"$SECRETS/tokens.txt"
chmod -R a+rX "$SECRETS"
CA=$SECRETS/tls/ca.pem
log "made a CA, a server certificate and a token in $SECRETS"

t0=$SECONDS
timeout "$T_CMD" "$DOCKER" run -d --name "$CONTAINER" -p 127.0.0.1:0:50051 \
  -v "$SECRETS:/etc/rescueplan:ro" -e RESCUEPLAN_LOG_LEVEL=info "$IMAGE" >/dev/null
wait_healthy "$CONTAINER" || die "the container did not become healthy"
HEALTHY_S=$((SECONDS - t0))
ADDR=$(timeout 10 "$DOCKER" port "$CONTAINER" 50051/tcp | grep -m1 '^127\.0\.0\.1:') || die "no mapped port"
log "healthy after ${HEALTHY_S}s; published on $ADDR"

timeout "$T_RPC" "$CLIENT" health --address "$ADDR" --tls-ca-file "$CA" ||
  die "host health check of $ADDR (TLS) failed"
log "host health check over TLS: SERVING"
# Refused: without the token, and in plaintext.
if timeout "$T_RPC" "$CLIENT" upload --address "$ADDR" --tls-ca-file "$CA" \
    --manifest "$SMOKE_MANIFEST" --no-progress >/dev/null 2>"$STATE/refused.err"; then
  die "an upload without the token was accepted"
fi
grep -q UNAUTHENTICATED "$STATE/refused.err" ||
  { sed 's/^/    | /' "$STATE/refused.err"; die "a call without the token failed, but not as UNAUTHENTICATED"; }
if timeout "$T_RPC" "$CLIENT" upload --address "$ADDR" --token "$TOKEN" \
    --manifest "$SMOKE_MANIFEST" --no-progress >/dev/null 2>&1; then
  die "a plaintext upload was accepted by the TLS server"
fi
log "without the token: UNAUTHENTICATED; in plaintext: refused"
timeout "$T_RPC" "$CLIENT" upload --address "$ADDR" --tls-ca-file "$CA" --token "$TOKEN" \
  --manifest "$SMOKE_MANIFEST" --no-progress >"$STATE/upload.out" 2>"$STATE/upload.err" ||
  { sed 's/^/    | /' "$STATE/upload.out" "$STATE/upload.err"; die "upload through $ADDR failed"; }
SESSION=$(tail -n 1 "$STATE/upload.out")
[ -n "$SESSION" ] || die "upload printed no session id"
log "uploaded docker/smoke/manifest.json into session $SESSION"
# The smoke manifest's query "across": (4,1) to (4,10) past one wall segment or two.
timeout "$T_RPC" "$CLIENT" plan --address "$ADDR" --tls-ca-file "$CA" --token "$TOKEN" \
  --session "$SESSION" --start 4,1 --goal 4,10 >"$STATE/plan.out" 2>&1 ||
  { sed 's/^/    | /' "$STATE/plan.out"; die "plan through $ADDR failed"; }
sed 's/^/    | /' "$STATE/plan.out"
log "upload + plan through $ADDR: ok"

t0=$SECONDS
timeout "$T_STOP" "$DOCKER" stop -t 20 "$CONTAINER" >/dev/null || die "docker stop failed"
STOP_S=$((SECONDS - t0))
code=$("$DOCKER" inspect -f '{{.State.ExitCode}}' "$CONTAINER")
timeout 10 "$DOCKER" logs --tail 5 "$CONTAINER" 2>&1 | sed 's/^/    | /'
[ "$code" = 0 ] || die "the server exited $code on SIGTERM (137 = it ignored SIGTERM and was killed)"
log "SIGTERM: server exited 0 in ${STOP_S}s"
timeout "$T_CMD" "$DOCKER" rm "$CONTAINER" >/dev/null

# ---------------------------------------------------------------------------------------------
log "step 6: docker-compose smoke test (server + one-shot smoke service)"
t0=$SECONDS
export RESCUEPLAN_IMAGE=$IMAGE RESCUEPLAN_PORT=0 RESCUEPLAN_SECRETS=$SECRETS RESCUEPLAN_TOKEN=$TOKEN
COMPOSE_UP=1
set +e
timeout "$T_COMPOSE" "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile smoke up \
  --no-build --no-color --exit-code-from smoke >"$STATE/compose.log" 2>&1
code=$?
set -e
sed 's/^/    | /' "$STATE/compose.log" | tail -n 60
[ "$code" = 0 ] || die "compose smoke service exited $code (124 = timed out after ${T_COMPOSE}s)"
server_code=$("$DOCKER" inspect -f '{{.State.ExitCode}}' "${PROJECT}_server_1" 2>/dev/null || echo "?")
timeout "$T_COMPOSE" "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile smoke \
  down --volumes --remove-orphans --timeout 15 >/dev/null 2>&1
COMPOSE_UP=0
[ "$server_code" = 0 ] || die "the compose server exited $server_code when compose stopped it"
COMPOSE_S=$((SECONDS - t0))
log "compose smoke test passed in ${COMPOSE_S}s (server exited 0 on stop)"

# ---------------------------------------------------------------------------------------------
log "step 7: docker-compose scale profile (Redis + two replicas + nginx grpc_pass)"
t0=$SECONDS
for target in redis balancer; do
  if ! timeout "$T_SCALE_BUILD" "$DOCKER" build --progress=plain -f docker/Dockerfile.scale \
      --target "$target" --build-arg "RESCUEPLAN_IMAGE=$IMAGE" -t "rescueplan-$target:latest" \
      docker >"$STATE/build-$target.log" 2>&1; then
    tail -n 40 "$STATE/build-$target.log" | sed 's/^/    | /'
    die "image rescueplan-$target failed to build (or timed out after ${T_SCALE_BUILD}s)"
  fi
done
log "built rescueplan-redis and rescueplan-balancer in $((SECONDS - t0))s"
export RESCUEPLAN_SCALE_PORT=0
COMPOSE_UP=1
set +e
timeout "$T_COMPOSE" "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile scale up \
  --no-build --no-color --exit-code-from scale-smoke scale-smoke >"$STATE/compose-scale.log" 2>&1
code=$?
set -e
sed 's/^/    | /' "$STATE/compose-scale.log" | tail -n 60
if [ "$code" != 0 ]; then
  for svc in redis replica1 replica2 balancer; do
    log "logs of $svc:"
    timeout 60 "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile scale logs --no-color \
      --tail 30 "$svc" 2>&1 | sed 's/^/    | /' || true
    cid=$(timeout 30 "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile scale ps -q "$svc" 2>/dev/null || true)
    [ -n "$cid" ] && timeout 30 "$DOCKER" inspect --format '{{json .State}}' $cid 2>&1 | sed 's/^/    | /' || true
  done
fi
[ "$code" = 0 ] || die "compose scale-smoke exited $code (124 = timed out after ${T_COMPOSE}s)"
grep -q "planned through replica2" "$STATE/compose-scale.log" || die "scale-smoke did not plan through replica2"
timeout "$T_COMPOSE" "$COMPOSE" -f docker/compose.yaml -p "$PROJECT" --profile scale \
  down --volumes --remove-orphans --timeout 15 >/dev/null 2>&1
COMPOSE_UP=0
SCALE_S=$((SECONDS - t0))
log "compose scale profile passed in ${SCALE_S}s"

log "summary: image $((size / 1000000)) MB; build ${BUILD_S}s; healthy ${HEALTHY_S}s; stop ${STOP_S}s; compose ${COMPOSE_S}s; scale ${SCALE_S}s"
