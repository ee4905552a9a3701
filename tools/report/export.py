"""One topic of a run as CSV, for MATLAB (readtable) and pandas (read_csv).

    /usr/bin/python3 tools/report/export.py --run DIR --topic NAME [--trial K] --csv
                                            [--plant-id P] [--all-attempts] [--out FILE]

NAME is a topic of README's topic table, with or without the "flexarm/" prefix, or one of the
recorder's derived tables:
  sensor, command, arm_estimate, ilc_input         one row per sample (t = idx T added)
  plant_trial, estimate_trial, command_trial       one row per trial record
  trial_control, trial_state, status               one row per message received (trial_control
                                                   with purpose and learning iteration)
  applied_input   PlantTrial.u, what the actuator applied, per sample
  trial_estimate  EstimateTrial.theta_a_hat, the whole-record estimate, per sample
  trial           per-iteration errors and ratio (what summary.json lists)
  attempt         what became of every attempt of every trial (status, reason)
Every row of a trial carries its attempt (a column after trial; for trial, after iteration).
By default only the rows of each trial's used attempt are written (the one the trial table and
the learner used; trial_control and trial_state also keep their rows of no attempt, attempt 0);
--all-attempts writes every attempt's rows (aborted, replaced, incomplete ones too). The
attempt table is always written whole. --trial K keeps one trial (the iteration for ilc_input
and trial). The first row is the header; a value the recorder stored as NULL (NaN) is written as
NaN. Exit status 0, 2 for a bad argument (the message names it).
"""

import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runio import SCHEMA_VERSIONS, USED, RunError, connect  # noqa: E402

# How a table's rows belong to attempts: "rows" (plant_id, trial, attempt: the used attempt's
# rows by default), "messages" (attempt 0: of no attempt, kept), None (no attempt column, or
# the table is about attempts itself).
# name: (table, trial column or None, columns, per-sample (adds t), order by, attempts)
TOPICS = {
    "sensor": ("sensor", "trial",
               ["plant_id", "trial", "attempt", "idx", "stamp_ns", "theta_m", "arm_acc",
                "theta_a_encoder"], True, "plant_id, trial, attempt, idx", "rows"),
    "command": ("command", "trial",
                ["plant_id", "trial", "attempt", "idx", "sensor_stamp_ns", "u_fb", "u_ilc", "u"],
                True, "plant_id, trial, attempt, idx", "rows"),
    "arm_estimate": ("estimate", "trial", ["plant_id", "trial", "attempt", "idx", "theta_a_hat"],
                     True, "plant_id, trial, attempt, idx", "rows"),
    "ilc_input": ("ilc_input", "iteration", ["plant_id", "iteration", "idx", "u"], True,
                  "plant_id, iteration, idx", None),
    "plant_trial": ("plant_trial", "trial",
                    ["plant_id", "trial", "attempt", "outcome", "start_ns", "end_ns",
                     "missed_commands", "reason", "samples"], False, "plant_id, trial, attempt",
                    "rows"),
    "estimate_trial": ("estimate_trial", "trial",
                       ["plant_id", "trial", "attempt", "estimator", "samples", "missing",
                        "missing_indices"], False, "plant_id, trial, attempt", "rows"),
    "command_trial": ("command_trial", "trial",
                      ["plant_id", "trial", "attempt", "samples", "answered"], False,
                      "plant_id, trial, attempt", "rows"),
    "trial_control": ("control", "trial",
                      ["stamp_ns", "plant_id", "trial", "attempt", "command", "samples",
                       "purpose", "iteration"], False, "rowid", "messages"),
    "trial_state": ("trial_state", "trial",
                    ["stamp_ns", "plant_id", "trial", "attempt", "phase", "idx"], False, "rowid",
                    "messages"),
    "status": ("status", None,
               ["stamp_ns", "role", "plant_id", "ready_trial", "messages_in", "messages_rejected",
                "messages_out", "last_error"], False, "rowid", None),
    "applied_input": ("applied_input", "trial", ["plant_id", "trial", "attempt", "idx", "u"],
                      True, "plant_id, trial, attempt, idx", "rows"),
    "trial_estimate": ("trial_estimate", "trial",
                       ["plant_id", "trial", "attempt", "idx", "theta_a_hat"], True,
                       "plant_id, trial, attempt, idx", "rows"),
    "trial": ("trial", "iteration",
              ["plant_id", "iteration", "attempt", "start_ns", "end_ns", "samples",
               "max_error_encoder", "max_error_estimate", "rms_error_encoder",
               "rms_error_estimate", "ratio"], False, "plant_id, iteration", None),
    "attempt": ("attempt", "trial", ["plant_id", "trial", "attempt", "status", "reason"], False,
                "plant_id, trial, attempt", None),
}


class ArgError(Exception):
    pass


def topic_key(name):
    key = name[len("flexarm/"):] if name.startswith("flexarm/") else name
    if key not in TOPICS:
        raise ArgError(f"--topic: unknown topic '{name}' (known: "
                       + ", ".join(f"flexarm/{k}" if k in _DDS else k for k in TOPICS) + ")")
    return key


_DDS = {"sensor", "command", "arm_estimate", "ilc_input", "plant_trial", "estimate_trial",
        "command_trial", "trial_control", "trial_state", "status"}


def fmt(v):
    if v is None:
        return "NaN"
    if isinstance(v, float):
        return repr(v)
    return v


def export(folder, topic, trial=None, plant_id=None, out=sys.stdout, all_attempts=False):
    """Writes the CSV to `out`; returns the number of data rows. Raises ArgError."""
    db_path = os.path.join(folder, "run.db")
    if not os.path.isdir(folder):
        raise ArgError(f"--run: {folder}: not a directory")
    if not os.path.isfile(db_path):
        raise ArgError(f"--run: {folder}: no run.db")
    key = topic_key(topic)
    table, trial_col, cols, per_sample, order, attempts = TOPICS[key]
    try:
        db = connect(db_path)
    except RunError as e:
        raise ArgError(f"--run: {e}")
    meta = dict(db.execute("SELECT key, value FROM meta"))
    if meta.get("schema_version") not in SCHEMA_VERSIONS:
        raise ArgError(f"--run: {db_path}: schema_version {meta.get('schema_version')}, this "
                       f"export reads schema_version {' or '.join(SCHEMA_VERSIONS)} (rows keyed "
                       "by attempt)")
    T = float(meta.get("sample_time", "nan"))
    where, args = [], []
    if trial is not None:
        if trial_col is None:
            raise ArgError(f"--trial: topic '{topic}' has no trial column")
        where.append(f"{trial_col} = ?")
        args.append(trial)
    if plant_id is not None:
        where.append("plant_id = ?")
        args.append(plant_id)
    if not all_attempts and attempts == "rows":
        where.append(USED)
    elif not all_attempts and attempts == "messages":
        where.append(f"(attempt = 0 OR {USED})")
    # Schema 2 has no purpose and iteration: its trials are learning trials of their own number.
    exprs = list(cols)
    if table == "control" and meta.get("schema_version") == "2":
        exprs = ["'learning'" if c == "purpose" else "trial" if c == "iteration" else c
                 for c in cols]
    sql = f"SELECT {', '.join(exprs)} FROM {table}"
    if where:
        sql += " WHERE " + " AND ".join(where)
    sql += f" ORDER BY {order}"
    rows = db.execute(sql, args).fetchall()
    if trial is not None and not rows:
        have = [r[0] for r in db.execute(f"SELECT DISTINCT {trial_col} FROM {table} "
                                         f"ORDER BY {trial_col}")]
        span = f"{have[0]} .. {have[-1]}" if have else "none"
        raise ArgError(f"--trial: no rows of '{topic}' for {trial_col} {trial} "
                       f"({trial_col}s recorded: {span})")
    w = csv.writer(out, lineterminator="\n")
    header = list(cols)
    idx_pos = cols.index("idx") if per_sample else None
    if per_sample:
        header.insert(idx_pos + 1, "t")
    w.writerow(header)
    for r in rows:
        vals = [fmt(v) for v in r]
        if per_sample:
            vals.insert(idx_pos + 1, repr(r[idx_pos] * T))
        w.writerow(vals)
    return len(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description="One topic of a run as CSV.")
    ap.add_argument("--run", required=True, help="results folder (with run.db)")
    ap.add_argument("--topic", required=True, help="topic name, e.g. flexarm/sensor or sensor")
    ap.add_argument("--trial", type=int, help="only this trial (iteration)")
    ap.add_argument("--plant-id", type=int, help="only this plant id")
    ap.add_argument("--all-attempts", action="store_true",
                    help="every attempt's rows (default: each trial's used attempt only)")
    ap.add_argument("--csv", action="store_true", help="CSV with a header row (the format)")
    ap.add_argument("--out", help="write to FILE instead of stdout")
    args = ap.parse_args(argv)
    try:
        if not args.csv:
            raise ArgError("--csv: give the output format (--csv is the one supported)")
        if args.out:
            tmp = args.out + ".part"
            try:
                with open(tmp, "w", newline="") as f:
                    export(args.run, args.topic, args.trial, args.plant_id, f, args.all_attempts)
                os.replace(tmp, args.out)
            except OSError as e:
                raise ArgError(f"--out: {e}")
            finally:
                if os.path.exists(tmp):
                    os.remove(tmp)
        else:
            export(args.run, args.topic, args.trial, args.plant_id, sys.stdout, args.all_attempts)
    except ArgError as e:
        print(f"export: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
