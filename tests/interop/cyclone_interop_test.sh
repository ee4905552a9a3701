#!/usr/bin/env bash
# A Cyclone DDS reader receives a running experiment's sensor samples and trial records intact.
#
#   cyclone_interop_test.sh BIN_DIR SOURCE_DIR WORK_DIR CYCLONE_READER DOMAIN
#
# Starts flexarm-cyclone-reader (Cyclone DDS, loopback only), then the services (Fast DDS,
# profile flexarm_participant_loopback: shared memory between them, UDPv4 on 127.0.0.1 towards
# the other vendor), and the supervisor for 3 learning trials once the reader is matched. Passes when the reader got the PlantTrial and
# EstimateTrial of every trial with the right sizes, its live sensor samples equal the
# PlantTrial's, and everything it received equals, as 17-digit text, what the recorder (Fast
# DDS) stored in run.db. Exit 0 pass, 1 fail, 77 skipped (Cyclone DDS not installed).
set -uo pipefail

BIN="${1:?bin dir}"
SRC="${2:?source dir}"
WORK="${3:?work dir}"
READER="${4:-}"
DOMAIN="${5:-164}"
ITERATIONS=3

say() { printf '[interop] %s\n' "$*"; }
fail() { say "FAIL: $*"; exit 1; }

if [ -z "$READER" ] || [ ! -x "$READER" ]; then
  say "SKIPPED: Cyclone DDS was not found at configure time (install cyclonedds-dev and cyclonedds-tools: tools/lab deps)"
  exit 77
fi
command -v sqlite3 >/dev/null || fail "sqlite3 is not installed"

rm -rf "$WORK"
mkdir -p "$WORK/logs"
PIDS=()
cleanup() {
  local p
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
}
trap cleanup EXIT

# Cyclone on 127.0.0.1 only, unicast discovery towards the Fast DDS participants' well-known
# ports (participant indices 0 .. 31, as the loopback profile's initial peers).
cat >"$WORK/cyclone.xml" <<'EOF'
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
EOF

CYCLONEDDS_URI="file://$WORK/cyclone.xml" "$READER" "$DOMAIN" "$ITERATIONS" 90 "$WORK/cyclone.txt" \
  >"$WORK/logs/cyclone_reader.log" 2>&1 &
READER_PID=$!
PIDS+=("$READER_PID")

common=(--config "$SRC/deploy/config/paper.yaml" --domain "$DOMAIN"
        --profile "$SRC/deploy/profiles/flexarm.xml"
        --participant-profile flexarm_participant_loopback --plant-id 0)
start() {
  local name="$1"
  shift
  "$BIN/flexarm-$name" "${common[@]}" "$@" >"$WORK/logs/$name.log" 2>&1 &
  PIDS+=("$!")
  eval "PID_$name=$!"
}
start recorder --db "$WORK/run.db"
start learner
start estimator
start controller
start plant --clock lockstep
# The supervisor starts the experiment once the Cyclone reader is matched with the writers of
# its three topics, so that it misses no trial record.
for i in $(seq 300); do
  grep -q "cyclone reader: matched" "$WORK/logs/cyclone_reader.log" && break
  kill -0 "$READER_PID" 2>/dev/null || break
  sleep 0.1
done
grep -q "cyclone reader: matched" "$WORK/logs/cyclone_reader.log" ||
  { cat "$WORK/logs/cyclone_reader.log"; fail "the Cyclone reader did not match the Fast DDS writers within 30 s"; }
start supervisor --iterations "$ITERATIONS"

# wait_pid PID SECONDS: waits for the child PID to exit; sets STATUS to its exit status, or
# to "timeout".
wait_pid() {
  local pid="$1" limit="$2" waited=0
  while kill -0 "$pid" 2>/dev/null; do
    [ "$waited" -ge $((limit * 10)) ] && { STATUS=timeout; return; }
    sleep 0.1
    waited=$((waited + 1))
  done
  wait "$pid"
  STATUS=$?
}

wait_pid "$PID_supervisor" 90; status=$STATUS
[ "$status" = 0 ] || { tail -n 20 "$WORK/logs/supervisor.log"; fail "the experiment did not complete (supervisor: $status)"; }
for name in recorder learner estimator controller plant; do
  eval "pid=\$PID_$name"
  wait_pid "$pid" 15; status=$STATUS
  [ "$status" = 0 ] || fail "$name ended with status $status"
done
wait_pid "$READER_PID" 30; status=$STATUS
cat "$WORK/logs/cyclone_reader.log"
[ "$status" = 0 ] || fail "the Cyclone reader reported status $status"

# One text per double on both sides: every field from FIRST on is read as a double and printed
# with %.17g (exact), and -0 as 0 (sqlite writes 0 as "0.0" and does not keep the sign of a
# zero); "-" stays.
normalize() {
  awk -v first="${1:-4}" '{ out = $1; for (i = 2; i <= NF; ++i) { v = $i + 0; out = out " " (i < first || $i == "-" ? $i : (v == 0 ? "0" : sprintf("%.17g", v))) } print out }'
}

# What Cyclone received against what the recorder stored.
DB="$WORK/run.db"
# (The rows of the attempt of each trial that the trial table and the learner used:
# attempt.status = 'used'.)
USED="(plant_id, trial, attempt) IN (SELECT plant_id, trial, attempt FROM attempt WHERE status = 'used')"
N1=$(sqlite3 "$DB" "SELECT samples FROM plant_trial WHERE plant_id = 0 AND trial = 0 AND $USED")
[ -n "$N1" ] && [ "$N1" -gt 1 ] || fail "run.db holds no PlantTrial 0"

grep '^T ' "$WORK/cyclone.txt" | normalize | sort -k2,2n -k3,3n -u >"$WORK/cyclone_trials.txt"
sqlite3 -separator ' ' "$DB" "SELECT 'T', s.trial, s.idx, printf('%!.17g', s.theta_m), printf('%!.17g', s.arm_acc), printf('%!.17g', s.theta_a_encoder), CASE WHEN a.u IS NULL THEN '-' ELSE printf('%!.17g', a.u) END FROM sensor s LEFT JOIN applied_input a ON a.plant_id = s.plant_id AND a.trial = s.trial AND a.attempt = s.attempt AND a.idx = s.idx WHERE s.plant_id = 0 AND s.trial BETWEEN 0 AND $ITERATIONS AND (s.plant_id, s.trial, s.attempt) IN (SELECT plant_id, trial, attempt FROM attempt WHERE status = 'used') ORDER BY s.trial, s.idx" \
  | normalize >"$WORK/db_trials.txt"
EXPECT=$(((ITERATIONS + 1) * N1))
[ "$(wc -l <"$WORK/cyclone_trials.txt")" -eq "$EXPECT" ] ||
  fail "Cyclone PlantTrial rows: $(wc -l <"$WORK/cyclone_trials.txt"), expected $EXPECT"
cmp -s "$WORK/cyclone_trials.txt" "$WORK/db_trials.txt" ||
  fail "PlantTrial as read by Cyclone differs from run.db: $(diff "$WORK/cyclone_trials.txt" "$WORK/db_trials.txt" | head -4 | tr '\n' ' ')"
say "PlantTrial: $EXPECT samples (4 trials x $N1), identical to run.db"

grep '^E ' "$WORK/cyclone.txt" | normalize | sort -k2,2n -k3,3n -u >"$WORK/cyclone_estimates.txt"
sqlite3 -separator ' ' "$DB" "SELECT 'E', trial, idx, printf('%!.17g', theta_a_hat) FROM trial_estimate WHERE plant_id = 0 AND trial BETWEEN 0 AND $ITERATIONS AND $USED ORDER BY trial, idx" \
  | normalize >"$WORK/db_estimates.txt"
cmp -s "$WORK/cyclone_estimates.txt" "$WORK/db_estimates.txt" ||
  fail "EstimateTrial as read by Cyclone differs from run.db: $(diff "$WORK/cyclone_estimates.txt" "$WORK/db_estimates.txt" | head -4 | tr '\n' ' ')"
say "EstimateTrial: $(wc -l <"$WORK/cyclone_estimates.txt") samples, identical to run.db"

# Live samples: every one Cyclone got equals the stored row, and every trial arrived complete
# (the reader was matched before the first).
# (The stamp is left out: a row the recorder back-filled from the PlantTrial has none.)
grep '^S ' "$WORK/cyclone.txt" | cut -d' ' -f1-3,5- | normalize | sort -u >"$WORK/cyclone_live.txt"
sqlite3 -separator ' ' "$DB" "SELECT 'S', trial, idx, printf('%!.17g', theta_m), printf('%!.17g', arm_acc), printf('%!.17g', theta_a_encoder) FROM sensor WHERE plant_id = 0 ORDER BY trial, idx" \
  | normalize | sort >"$WORK/db_live.txt"
MISSING=$(comm -23 "$WORK/cyclone_live.txt" "$WORK/db_live.txt" | wc -l)
[ "$MISSING" -eq 0 ] || fail "$MISSING live sensor samples read by Cyclone are not in run.db as they are: $(comm -23 "$WORK/cyclone_live.txt" "$WORK/db_live.txt" | head -2 | tr '\n' ' ')"
for k in $(seq 0 "$ITERATIONS"); do
  got=$(awk -v k="$k" '$2 == k' "$WORK/cyclone_live.txt" | wc -l)
  [ "$got" -eq "$N1" ] || fail "trial $k: Cyclone got $got of $N1 live sensor samples"
done
say "live sensor: $(wc -l <"$WORK/cyclone_live.txt") samples, each identical to run.db; trials 0 .. $ITERATIONS complete"
say "PASS"
