#!/usr/bin/env bash
# The docker-compose deployment run for real, on Debian's podman (Docker API on a private
# socket, tests/compose/podman_env.sh) driven by Debian's docker-compose (v1):
#
#   compose_test.sh CASE BIN_DIR SRC_DIR WORK_DIR DOMAIN
#
#   image    the base image (debootstrap, cached in BUILD_DIR/compose/podman/base) and the
#            project's image flexarm-ilc:latest from deploy/Dockerfile (podman build, host
#            network, the host build's ccache as the build's, the packages this machine's apt
#            downloaded as its apt cache); its size, build time and ccache hits in
#            WORK_DIR/image.json
#   lab      docker-compose up of deploy/docker-compose.yml (+ tests/compose/compose.test.yml:
#            a 3-iteration copy of paper.yaml), waits for the supervisor to end, checks what
#            the recorder stored (every trial 0..K once, used, with all its samples) against a
#            host run of flexarm-run --skip-identify with the same config (the trial table
#            within 1e-12 relative), docker-compose down, no container left
#   restart  as lab with 6 iterations; mid-run, with the plant's process stopped (SIGSTOP) once
#            trial 2 has started, the learner's container process is killed (SIGKILL):
#            compose's restart policy (on-failure) brings it back, it resumes from
#            learner_state/ on the results volume, the plant goes on (SIGCONT), the run ends
#            with the undisturbed table
#   remote   deploy/docker-compose.remote-learner.yml as two compose projects standing for
#            two hosts (rig: discovery, loop, supervisor; learner host: learner, recorder)
#
# Host networking on 127.0.0.1 only (FLEXARM_INTERFACE, the discovery server's address), no
# network is created; DOMAIN keeps the case apart (discovery server port 11811 + DOMAIN - 120,
# the bridge's 8765 + DOMAIN - 120). Exit 0 pass, 1 fail, 77 skipped (podman or debootstrap
# cannot run here). Every step's log is in WORK_DIR.
set -uo pipefail

CASE="$1" BIN="$2" SRC="$3" WORK="$4" DOMAIN="$5"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BUILD_DIR="$(cd "$BIN/.." && pwd)"
IMAGE="flexarm-ilc:latest"
PROJECT="flexarm${DOMAIN}"
DS_PORT=$((11811 + DOMAIN - 120))
BRIDGE_PORT=$((8765 + DOMAIN - 120))
UID_FLEXARM=10001
# shellcheck source=podman_env.sh
source "$HERE/podman_env.sh"

# ccache_counts DIR: "HITS MISSES" of the ccache in DIR so far (0 0 without ccache)
ccache_counts() {
  command -v ccache >/dev/null 2>&1 || { echo "0 0"; return; }
  CCACHE_DIR="$1" ccache --print-stats 2>/dev/null | awk '
    $1 == "direct_cache_hit" || $1 == "preprocessed_cache_hit" { h += $2 }
    $1 == "cache_miss" { m += $2 }
    END { printf "%d %d\n", h, m }'
}
log() { printf '[compose %s] %s\n' "$CASE" "$*" | tee -a "$WORK/test.log" >&2; }
fail() { log "FAIL: $*"; cleanup; exit 1; }
skip() { printf '[compose %s] SKIP: %s\n' "$CASE" "$*" >&2; exit 77; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

reason="$(podman_missing)"
[ -z "$reason" ] || skip "$reason"

rm -rf "$WORK"
mkdir -p "$WORK"
WORK="$(cd "$WORK" && pwd)" SRC="$(cd "$SRC" && pwd)" BIN="$(cd "$BIN" && pwd)"
podman_env_init "$BUILD_DIR/compose/podman"

PROJECTS=()
cleanup() {
  local p
  [ -n "${STOPPED_PID:-}" ] && kill -CONT "$STOPPED_PID" 2>/dev/null
  for p in "${PROJECTS[@]}"; do
    [ -f "$WORK/compose_logs_$p.log" ] || compose_p "$p" logs --no-color >"$WORK/compose_logs_$p.log" 2>&1
    compose_p "$p" down --remove-orphans -t 10 >>"$WORK/down.log" 2>&1 || true
  done
  PROJECTS=()
  podman_service_stop
}
trap 'cleanup' EXIT
trap 'cleanup; exit 130' INT TERM

# the machine's hard limits for the real-time services' ulimits (compose.test.yml says why)
rtprio_hard="$(ulimit -Hr)" memlock_hard="$(ulimit -Hl)"
[ "$rtprio_hard" = unlimited ] && rtprio_hard=99
[ "$rtprio_hard" -gt 99 ] && rtprio_hard=99
if [ "$memlock_hard" = unlimited ]; then memlock_hard=-1; else memlock_hard=$((memlock_hard * 1024)); fi
export FLEXARM_TEST_RTPRIO="$rtprio_hard" FLEXARM_TEST_MEMLOCK="$memlock_hard"

# compose_p PROJECT ARGS...: docker-compose on the project's files and settings.
COMPOSE_FILES=(-f "$SRC/deploy/docker-compose.yml")
compose_p() {
  local p="$1"
  shift
  (cd "$SRC/deploy" && env FLEXARM_DOMAIN="$DOMAIN" FLEXARM_IMAGE="$IMAGE" \
    FLEXARM_PARTICIPANT_PROFILE=flexarm_discovery_client FLEXARM_INTERFACE=127.0.0.1 \
    FLEXARM_DISCOVERY_SERVER="127.0.0.1:$DS_PORT" FLEXARM_DISCOVERY_LISTEN=127.0.0.1 \
    FLEXARM_DISCOVERY_PORT="$DS_PORT" FLEXARM_BRIDGE_PORT="$BRIDGE_PORT" \
    FLEXARM_CONFIG=/etc/flexarm/experiment.yaml FLEXARM_TEST_CONFIG_DIR="$WORK/config" \
    FLEXARM_RESULTS="$WORK/results" FLEXARM_CLOCK=lockstep COMPOSE_HTTP_TIMEOUT=300 \
    docker-compose -p "$p" "${COMPOSE_FILES[@]}" -f "$HERE/compose.test.yml" "$@")
}

podman_service_start "$WORK/podman.sock" "$WORK/podman_service.log" ||
  fail "podman system service did not start: $(tail -5 "$WORK/podman_service.log")"

# ---------------------------------------------------------------------------- image
if [ "$CASE" = image ]; then
  t0="$(now)"
  # the packages this machine has downloaded, for debootstrap and the image's apt
  apt_archive_seed "$PODMAN_HOME/debs"
  base_image "$WORK/base_image.log" || fail "the base image: $(tail -5 "$WORK/base_image.log")"
  base_s="$(since "$t0")"
  log "base image in $base_s s"
  # the host build's ccache (tools/lab: CCACHE_DIR, default BUILD_DIR/ccache)
  ccache_dir="${FLEXARM_IMAGE_CCACHE:-${CCACHE_DIR:-$BUILD_DIR/ccache}}"
  mkdir -p "$ccache_dir"
  debs_before="$(find "$PODMAN_HOME/debs" -maxdepth 1 -name '*.deb' | wc -l)"
  stats0="$(ccache_counts "$ccache_dir")"
  t1="$(now)"
  # the machine's CA bundle (a TLS proxy's CA) for the build's one download (uPlot)
  ca="${CURL_CA_BUNDLE:-${SSL_CERT_FILE:-/etc/ssl/certs/ca-certificates.crt}}"
  ca_args=()
  [ -f "$ca" ] && ca_args=(-v "$ca:/run/host-ca.crt:ro" --build-arg CURL_CA_BUNDLE=/run/host-ca.crt)
  (cd "$SRC" && podman build --network host -v "$ccache_dir:/ccache" \
    -v "$PODMAN_HOME/debs:/var/cache/apt/archives" "${ca_args[@]}" \
    -f deploy/Dockerfile -t "$IMAGE" .) >"$WORK/image_build.log" 2>&1 ||
    fail "podman build: $(tail -20 "$WORK/image_build.log")"
  build_s="$(since "$t1")"
  size="$(podman image inspect --format '{{.Size}}' "$IMAGE")"
  read -r hit0 miss0 <<<"$stats0"
  read -r hit1 miss1 <<<"$(ccache_counts "$ccache_dir")"
  hits=$((hit1 - hit0)) misses=$((miss1 - miss0))
  downloaded=$(($(find "$PODMAN_HOME/debs" -maxdepth 1 -name '*.deb' | wc -l) - debs_before))
  log "image $IMAGE: built in $build_s s, $((size / 1000000)) MB; ccache: $hits hits, $misses misses; apt downloaded $downloaded packages the machine did not have"
  # the services' user, and that every binary the compose files name is in the image
  out="$(podman run --rm --network host "$IMAGE" sh -c 'id -u; id -g; for b in flexarm-plant flexarm-controller flexarm-estimator flexarm-learner flexarm-recorder flexarm-supervisor flexarm-bridge flexarm-monitor fast-discovery-server; do command -v $b >/dev/null || echo "missing $b"; done' 2>&1)"
  echo "$out" >"$WORK/image_check.log"
  [ "$(sed -n 1,2p <<<"$out" | paste -sd: -)" = "$UID_FLEXARM:$UID_FLEXARM" ] ||
    fail "the image does not run as uid:gid $UID_FLEXARM:$UID_FLEXARM: $out"
  grep -q missing <<<"$out" && fail "the image lacks: $out"
  podman images >"$WORK/images.txt" 2>&1
  printf '{"base_image_s": %s, "image_build_s": %s, "image_size_bytes": %s, "ccache_hits": %s, "ccache_misses": %s, "apt_downloaded": %s}\n' \
    "$base_s" "$build_s" "$size" "$hits" "$misses" "$downloaded" >"$WORK/image.json"
  cat "$WORK/image.json" >&2
  exit 0
fi

podman image exists "$IMAGE" || skip "no image $IMAGE (the test compose_image builds it)"

# ----------------------------------------------------------------------- the experiment
case "$CASE" in
  lab | remote) K=3 ;;
  restart) K=6 ;;
  *) fail "unknown case $CASE" ;;
esac
mkdir -p "$WORK/config" "$WORK/results" "$WORK/host"
sed -E "s/iterations: *[0-9]+/iterations: $K/" "$SRC/deploy/config/paper.yaml" >"$WORK/config/experiment.yaml"
grep -q "iterations: $K}" "$WORK/config/experiment.yaml" || fail "no ilc.iterations in paper.yaml"
chmod -R a+rX "$WORK/config"
# the services run as uid 10001 in the image: the results volume is theirs
chown "$UID_FLEXARM:$UID_FLEXARM" "$WORK/results"

# The reference: the same config and iterations on the host (flexarm-run, lockstep).
t0="$(now)"
"$BIN/flexarm-run" --bin-dir "$BIN" --root "$SRC" --config "$WORK/config/experiment.yaml" \
  --skip-identify --domain "$DOMAIN" --out "$WORK/host" >"$WORK/host_run.log" 2>&1 ||
  fail "the host run: $(tail -5 "$WORK/host_run.log")"
log "host run ($K iterations) in $(since "$t0") s"

cname() { echo "${1}_${2}_1"; }  # docker-compose v1's container name

t_up="$(now)"
if [ "$CASE" = remote ]; then
  COMPOSE_FILES=(-f "$SRC/deploy/docker-compose.yml" -f "$SRC/deploy/docker-compose.remote-learner.yml")
  RIG="${PROJECT}rig" LAB="${PROJECT}lab"
  PROJECTS=("$LAB" "$RIG")
  compose_p "$RIG" up -d --no-build >"$WORK/up_rig.log" 2>&1 || fail "up (rig): $(tail -5 "$WORK/up_rig.log")"
  compose_p "$RIG" ps >>"$WORK/up_rig.log" 2>&1
  grep -q "_learner_\|_recorder_" <(podman ps --filter "label=com.docker.compose.project=$RIG" --format '{{.Names}}') &&
    fail "the rig's project started the learner or the recorder"
  compose_p "$LAB" --profile learner-host up -d --no-build learner recorder >"$WORK/up_lab.log" 2>&1 ||
    fail "up (learner host): $(tail -5 "$WORK/up_lab.log")"
  SUP="$(cname "$RIG" supervisor)" LEARNER="$(cname "$LAB" learner)" PLANT="$(cname "$RIG" plant)"
else
  PROJECTS=("$PROJECT")
  compose_p "$PROJECT" up -d --no-build >"$WORK/up.log" 2>&1 || fail "up: $(tail -5 "$WORK/up.log")"
  SUP="$(cname "$PROJECT" supervisor)" LEARNER="$(cname "$PROJECT" learner)"
  PLANT="$(cname "$PROJECT" plant)"
fi
log "up in $(since "$t_up") s"
podman ps -a --format '{{.Names}} {{.Status}}' >"$WORK/ps_up.txt" 2>&1

trials_in_db() {
  sqlite3 -readonly "$WORK/results/run.db" \
    "SELECT COUNT(*) FROM trial WHERE plant_id = 0" 2>/dev/null || echo 0
}

if [ "$CASE" = restart ]; then
  # Mid-run, without a race against the lockstep loop (a trial takes a fraction of a second,
  # and on a loaded machine the container's log can lag behind by as much): the plant's
  # process is stopped (SIGSTOP, the lockstep loop then waits for it) as soon as its log shows
  # trial 2 started (2 updates learned), inside that trial or a later one or between two; the
  # learner's container process then gets SIGKILL and dies as in a crash: the container exits
  # 137, compose's on-failure policy starts it again, it resumes from learner_state/ on the
  # volume; once it is running again the plant goes on (SIGCONT).
  plant_log="$(podman inspect --format '{{.HostConfig.LogConfig.Path}}' "$PLANT" 2>/dev/null)"
  [ -f "$plant_log" ] || fail "no log file of $PLANT ($plant_log)"
  # the container's init (catatonit, init: true) and the service, its child
  plant_init="$(podman inspect --format '{{.State.Pid}}' "$PLANT")"
  plant_pid="$(pgrep -P "$plant_init" | head -1)"
  [ -n "$plant_pid" ] || fail "no plant process under $PLANT's init (pid $plant_init)"
  deadline=$(($(date +%s) + 120))
  until grep -q "plant 0: trial 2 started" "$plant_log"; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "the plant did not start trial 2 within 120 s"
    sleep 0.005
  done
  kill -STOP "$plant_pid" || fail "kill -STOP $plant_pid"
  STOPPED_PID="$plant_pid"
  # the plant stopped, its log catches up with all it wrote
  sleep 0.5
  last="$(grep -o 'plant 0: trial [0-9]* started' "$plant_log" | tail -1 | awk '{print $4}')"
  grep -q "plant 0: trial $K completed" "$plant_log" &&
    fail "the experiment was over before the plant was stopped"
  if grep -q "plant 0: trial $last completed" "$plant_log"; then
    where="after trial $last"
  else
    where="inside trial $last"
  fi
  stored="$(trials_in_db)"
  pid="$(podman inspect --format '{{.State.Pid}}' "$LEARNER")"
  [ -n "$pid" ] && [ "$pid" != 0 ] || fail "no learner process"
  restarts_before="$(podman inspect --format '{{.RestartCount}}' "$LEARNER")"
  kill -KILL "$pid" || fail "kill $pid"
  log "the plant stopped $where ($stored trials stored); killed the learner's container process (pid $pid, SIGKILL)"
  for _ in $(seq 1 300); do
    [ "$(podman inspect --format '{{.RestartCount}} {{.State.Status}}' "$LEARNER")" = \
      "$((restarts_before + 1)) running" ] && break
    sleep 0.1
  done
  log "learner: $(podman inspect --format 'restarts {{.RestartCount}}, {{.State.Status}}' "$LEARNER")"
  kill -CONT "$plant_pid"
  STOPPED_PID=""
fi

# The supervisor ends when the experiment is done.
code="$(timeout 240 podman wait "$SUP" 2>>"$WORK/wait.log")" || fail "the supervisor did not end within 240 s"
log "supervisor exited $code after $(since "$t_up") s"
podman logs "$SUP" >"$WORK/supervisor.log" 2>&1
[ "$code" = 0 ] || fail "the supervisor exited $code: $(tail -5 "$WORK/supervisor.log")"
# the recorder stores the last trial's record as it arrives: wait for it
for _ in $(seq 1 100); do
  [ "$(trials_in_db)" -ge $((K + 1)) ] && break
  sleep 0.1
done
podman ps -a --format '{{.Names}} {{.Status}} restarts={{.Restarts}}' >"$WORK/ps_end.txt" 2>&1

if [ "$CASE" = restart ]; then
  restarts="$(podman inspect --format '{{.RestartCount}}' "$LEARNER")"
  log "learner restarts: $restarts (before the kill: $restarts_before)"
  [ "$restarts" -gt "$restarts_before" ] || fail "the learner was not restarted (restart count $restarts)"
  podman logs "$LEARNER" >"$WORK/learner.log" 2>&1
  grep -qi "resum" "$WORK/learner.log" || log "note: no 'resum' line in the learner's log"
fi

# Logs of every service, then down.
for p in "${PROJECTS[@]}"; do compose_p "$p" logs --no-color >"$WORK/compose_logs_$p.log" 2>&1; done
t_down="$(now)"
for p in "${PROJECTS[@]}"; do
  compose_p "$p" down --remove-orphans -t 10 >>"$WORK/down.log" 2>&1 || fail "down $p: $(tail -5 "$WORK/down.log")"
done
left="$(for p in "${PROJECTS[@]}"; do podman ps -a --filter "label=com.docker.compose.project=$p" --format '{{.Names}} {{.Status}}'; done)"
PROJECTS=()
[ -z "$left" ] || fail "containers left after down: $left"
log "down in $(since "$t_down") s, no container left"

# What the recorder stored against the host run.
/usr/bin/python3 - "$WORK/host/run.db" "$WORK/results/run.db" "$K" >"$WORK/compare.log" 2>&1 <<'PY'
import sqlite3, sys
host, cont, K = sys.argv[1], sys.argv[2], int(sys.argv[3])
def rows(db, q):
    c = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
    r = c.execute(q).fetchall()
    c.close()
    return r
bad = []
q = ("SELECT iteration, attempt, max_error_encoder, max_error_estimate, rms_error_encoder, "
     "rms_error_estimate, ratio FROM trial WHERE plant_id = 0 ORDER BY iteration")
h, c = rows(host, q), rows(cont, q)
print("iteration attempt max|e|enc max|e|est rms_enc rms_est ratio (container)")
for r in c: print(*r)
if [r[0] for r in c] != list(range(K + 1)): bad.append("container trials %s, want 0..%d" % ([r[0] for r in c], K))
if [r[0] for r in h] != list(range(K + 1)): bad.append("host trials %s, want 0..%d" % ([r[0] for r in h], K))
for a, b in zip(h, c):
    for name, x, y in zip(("max_error_encoder", "max_error_estimate", "rms_error_encoder",
                           "rms_error_estimate", "ratio"), a[2:], b[2:]):
        if abs(x - y) > 1e-12 * max(abs(x), abs(y), 1e-300):
            bad.append("trial %d %s: host %.17g, container %.17g" % (a[0], name, x, y))
# every trial's samples: the same count per (trial, used attempt) in every per-sample table
tables = [t for (t,) in rows(cont, "SELECT name FROM sqlite_master WHERE type = 'table'")]
used = rows(cont, "SELECT trial, attempt FROM attempt WHERE plant_id = 0 AND status = 'used' ORDER BY trial")
if [t for t, _ in used] != list(range(K + 1)): bad.append("used attempts %s" % used)
for t in tables:
    cols = [r[1] for r in rows(cont, "PRAGMA table_info(%s)" % t)]
    if not {"plant_id", "trial", "attempt"} <= set(cols) or t == "attempt": continue
    q = ("SELECT trial, COUNT(*) FROM %s WHERE plant_id = 0 AND (trial, attempt) IN "
         "(SELECT trial, attempt FROM attempt WHERE plant_id = 0 AND status = 'used') "
         "GROUP BY trial ORDER BY trial" % t)
    hc, cc = rows(host, q), rows(cont, q)
    print("%s: %s" % (t, cc))
    if hc != cc: bad.append("table %s rows per trial: host %s, container %s" % (t, hc, cc))
for b in bad: print("MISMATCH", b)
sys.exit(1 if bad else 0)
PY
status=$?
cat "$WORK/compare.log" >>"$WORK/test.log"
[ "$status" -eq 0 ] || fail "the recorder's database differs from the host run: $(grep MISMATCH "$WORK/compare.log" | head -5)"
log "PASS: trials 0..$K stored, every sample, the host run's table; $(since "$t_up") s from up"
exit 0
