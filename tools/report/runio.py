"""Reading one results folder (results/<run>/) for the figures, the report and the exports.

A run folder holds run.db (SQLite, the recorder's tables, see
services/recorder_db/run_database.hpp), summary.json and config.yaml (flexarm-run), and, when
the run identified the model, identified_model.yaml, identification.json, identification.csv
(the identification record) and config_identified.yaml (the config the services ran with).
The design comes from `flexarm-design --json` of the config the services ran with; it is
cached in DIR/design.json.

Every trial-scoped row of run.db carries the attempt it belongs to; the attempt table says what
became of each ('used', 'completed', 'aborted', 'incomplete'). The figures, the report and the
trial table read the used attempts (USED below): the attempt whose records the trial row, every
metric and the learner used.
"""

import argparse
import copy
import datetime
import hashlib
import json
import math
import os
import sqlite3
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# The schema_version of run.db this code reads (services/recorder_db/run_database.hpp).
SCHEMA_VERSION = "3"
# The versions it reads: 2 is 3 without control.purpose and .iteration (every trial a learning
# trial of iteration = trial).
SCHEMA_VERSIONS = ("2", "3")

# SQL condition on a row with plant_id, trial, attempt columns: of the trial's used attempt.
USED = ("(plant_id, trial, attempt) IN (SELECT plant_id, trial, attempt FROM attempt "
        "WHERE status = 'used')")

# The per-sample and per-record tables whose rows belong to an attempt.
ATTEMPT_TABLES = ("sensor", "command", "estimate", "applied_input", "trial_estimate",
                  "plant_trial", "estimate_trial", "command_trial")


class RunError(Exception):
    """A run folder that cannot be read; the message names the file and what is wrong."""


def run_from_command_line(prog, description, argv=None):
    """The Run of `--run DIR [--bin-dir DIR]` on the command line of tool `prog`, or None after
    printing "prog: --run: why" to stderr (the caller exits with 2)."""
    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("--run", required=True, help="results folder (with run.db)")
    ap.add_argument("--bin-dir", help="where flexarm-design is (default build/bin)")
    args = ap.parse_args(argv)
    try:
        return Run(args.run, args.bin_dir)
    except RunError as e:
        print(f"{prog}: --run: {e}", file=sys.stderr)
        return None


def default_bin_dir():
    build = os.environ.get("FLEXARM_BUILD_DIR", os.path.join(ROOT, "build"))
    return os.path.join(build, "bin")


def run_json_tool(bin_dir, tool_name, who, out, prefix, json_name, args):
    """Runs BIN_DIR/TOOL_NAME --json --out OUT/JSON_NAME ARGS (stdout discarded; its errors go
    to stderr) into OUT, default results/PREFIX-<timestamp>/. Returns (status, document, out):
    status 2 with a message on stderr when the tool is not built, the tool's status when it
    fails (document None), else 0 and the JSON it wrote."""
    tool = os.path.join(bin_dir or default_bin_dir(), tool_name)
    if not os.access(tool, os.X_OK):
        print(f"{who}: --bin-dir: {tool} is not built (tools/lab build)", file=sys.stderr)
        return 2, None, out
    out = out or os.path.join(
        ROOT, "results", prefix + "-" + datetime.datetime.now().strftime("%Y%m%d-%H%M%S"))
    os.makedirs(out, exist_ok=True)
    js = os.path.join(out, json_name)
    p = subprocess.run([tool, "--json", "--out", js] + list(args), stdout=subprocess.DEVNULL)
    if p.returncode != 0:
        return p.returncode, None, out
    with open(js) as f:
        return 0, json.load(f), out


def connect(db_path, readonly=True):
    if not os.path.isfile(db_path):
        raise RunError(f"{db_path}: no such file")
    if readonly:
        return sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
    return sqlite3.connect(db_path)


def nan_if_none(v):
    return math.nan if v is None else v


class Run:
    """The data of one run, read lazily from its folder."""

    def __init__(self, folder, bin_dir=None):
        self.folder = os.path.abspath(folder)
        self.bin_dir = bin_dir or default_bin_dir()
        self.db_path = os.path.join(self.folder, "run.db")
        if not os.path.isdir(self.folder):
            raise RunError(f"{self.folder}: not a directory")
        self.db = connect(self.db_path)
        try:
            self.meta = dict(self.db.execute("SELECT key, value FROM meta"))
        except sqlite3.DatabaseError as e:
            raise RunError(f"{self.db_path}: not a run database ({e})")
        version = self.meta.get("schema_version")
        if version not in SCHEMA_VERSIONS:
            raise RunError(f"{self.db_path}: schema_version {version}, this report reads "
                           f"schema_version {' or '.join(SCHEMA_VERSIONS)} (rows keyed by "
                           "attempt)")
        try:
            self.T = float(self.meta["sample_time"])
            self.N = int(self.meta["samples"])
        except (KeyError, ValueError) as e:
            raise RunError(f"{self.db_path}: meta table lacks sample_time/samples ({e})")
        ids = [i for i in self.meta.get("plant_ids", "0").split(",") if i]
        # Every plant the recorder served (a lab of several rigs: --plants N); the figures and
        # tables of one rig are of the first.
        self.plant_ids = [int(i) for i in ids] or [0]
        self.plant_id = self.plant_ids[0]
        # Where this rig's own files are (identification, design, figures, report.html): the
        # run folder for the first rig, plants/P for rig P of several (tools/run/main.cpp).
        self.rig_dir = self.folder
        self._design = None
        self._design_error = None

    def for_rig(self, plant_id):
        """The same run seen as rig plant_id: its rows, its files in plants/P, its summary."""
        if plant_id not in self.plant_ids:
            raise RunError(f"{self.db_path}: plant {plant_id} is not one of the run's plants "
                           f"{self.plant_ids}")
        rig = copy.copy(self)
        rig.plant_id = plant_id
        if plant_id != self.plant_ids[0]:
            rig.rig_dir = os.path.join(self.folder, "plants", str(plant_id))
        rig._design = None
        rig._design_error = None
        return rig

    # ---- files beside run.db ----
    def path(self, name):
        return os.path.join(self.folder, name)

    def rig_path(self, name):
        """A file of this rig: in the run folder for the first rig, in plants/P for another."""
        return os.path.join(self.rig_dir, name)

    def summary(self):
        """summary.json; seen as another rig than the first, with that rig's trials,
        completed and restarts (its entry of "plants") in place of the first rig's."""
        p = self.path("summary.json")
        if not os.path.isfile(p):
            return None
        with open(p) as f:
            s = json.load(f)
        if self.plant_id != self.plant_ids[0]:
            for rig in s.get("plants") or []:
                if rig.get("plant_id") == self.plant_id:
                    s = dict(s)
                    for key in ("trials", "completed", "restarts"):
                        if key in rig:
                            s[key] = rig[key]
        return s

    def config_text(self):
        p = self.path("config.yaml")
        if os.path.isfile(p):
            with open(p, encoding="utf-8") as f:
                return f.read()
        return self.meta.get("config", "")

    def identification(self):
        """identification.json of the identification stage, or None (e.g. --skip-identify)."""
        p = self.rig_path("identification.json")
        if not os.path.isfile(p):
            return None
        with open(p) as f:
            return json.load(f)

    def design_config(self):
        """The config the services ran with: config_identified.yaml (model: the estimate,
        simulator.model: the true plant) after an identification, else config.yaml."""
        ident = self.rig_path("config_identified.yaml")
        return ident if os.path.isfile(ident) else self.path("config.yaml")

    def identification_validation(self):
        """(t, measured, simulated) theta_m on the validation half, means removed, from
        identification.json and identification.csv; None when either lacks them."""
        ident = self.identification()
        csv_path = self.rig_path("identification.csv")
        if not ident or not os.path.isfile(csv_path):
            return None
        val = ident.get("validation") or {}
        sim = val.get("simulated")
        first = val.get("first_sample")
        mean = (ident.get("means_removed") or {}).get("theta_m")
        if sim is None or first is None or mean is None:
            return None
        t, y = [], []
        with open(csv_path) as f:
            header = f.readline().strip().split(",")
            if "t" not in header or "theta_m" not in header:
                raise RunError(f"{csv_path}: header {header} lacks t, theta_m")
            it, iy = header.index("t"), header.index("theta_m")
            for line in f:
                cols = line.strip().split(",")
                if len(cols) == len(header):
                    t.append(float(cols[it]))
                    y.append(float(cols[iy]))
        if len(y) - first != len(sim):
            raise RunError(f"{csv_path}: {len(y)} samples, but identification.json has "
                           f"{first} + {len(sim)}")
        return t[first:], [v - mean for v in y[first:]], sim

    def design(self):
        """flexarm-design --json of the run's config; raises RunError.

        Cached in design.json as {"config_sha256": ..., "design": ...}: a changed config.yaml
        is designed again."""
        if self._design is not None:
            return self._design
        if self._design_error is not None:
            raise RunError(self._design_error)
        cache = self.rig_path("design.json")
        cfg = self.design_config()
        tool = os.path.join(self.bin_dir, "flexarm-design")
        if not os.path.isfile(cfg):
            self._design_error = f"{cfg}: no such file (needed by flexarm-design)"
            raise RunError(self._design_error)
        # The identification record, when the run has one, gives the frequency condition
        # with a measured G too (flexarm-design --identification).
        record = self.rig_path("identification.csv")
        extra = ["--identification", record] if os.path.isfile(record) else []
        h = hashlib.sha256()
        for path in [cfg] + extra[1:]:
            with open(path, "rb") as f:
                h.update(f.read())
        digest = h.hexdigest()
        if os.path.isfile(cache):
            try:
                with open(cache) as f:
                    cached = json.load(f)
                if cached.get("config_sha256") == digest and "reference" in cached["design"]:
                    self._design = cached["design"]
                    return self._design
            except (ValueError, KeyError, TypeError, AttributeError):
                pass
        if not os.access(tool, os.X_OK):
            self._design_error = f"{tool}: not built (tools/lab build)"
            raise RunError(self._design_error)
        p = subprocess.run([tool, "--json", "--config", cfg] + extra, capture_output=True,
                           text=True)
        if p.returncode != 0:
            self._design_error = (f"flexarm-design --config {cfg} exited with status "
                                  f"{p.returncode}: {p.stderr.strip()[:400]}")
            raise RunError(self._design_error)
        self._design = json.loads(p.stdout)
        with open(cache, "w") as f:
            json.dump({"config_sha256": digest, "design": self._design}, f)
        return self._design

    # ---- the database ----
    def query(self, sql, args=()):
        return self.db.execute(sql, args).fetchall()

    def purposes(self):
        """{trial: (purpose, learning iteration)} from the supervisor's commands as the recorder
        stored them (control.purpose, .iteration; a run recorded before they existed, schema 2:
        {})."""
        cols = {r[1] for r in self.query("PRAGMA table_info(control)")}
        if "purpose" not in cols:
            return {}
        rows = self.query("SELECT trial, MIN(purpose), MIN(iteration) FROM control WHERE "
                          "plant_id = ? AND command IN ('reset', 'start') GROUP BY trial",
                          (self.plant_id,))
        return {r[0]: (r[1], r[2]) for r in rows}

    def trials(self, purpose="learning"):
        """Rows of the trial table as dicts (attempt: the used attempt), of the trials of
        `purpose` ("learning", "adjoint", or None: every trial), by trial. "trial" is the
        trial's number, "iteration" its learning iteration (the same for every law but
        model_free, whose adjoint trials sit between the learning ones), "purpose" what it was
        for."""
        cols = ["iteration", "attempt", "start_ns", "end_ns", "samples", "max_error_encoder",
                "max_error_estimate", "rms_error_encoder", "rms_error_estimate", "ratio"]
        rows = self.query(f"SELECT {', '.join(cols)} FROM trial WHERE plant_id = ? "
                          "AND iteration >= 0 ORDER BY iteration", (self.plant_id,))
        purposes = self.purposes()
        out = []
        for r in rows:
            t = dict(zip(cols, map(nan_if_none, r)))
            t["trial"] = t["iteration"]
            t["purpose"], t["iteration"] = purposes.get(t["trial"], ("learning", t["trial"]))
            if purpose is None or t["purpose"] == purpose:
                out.append(t)
        return out

    def series(self, table, column, trial, key="trial", attempt=None):
        """(idx list, values list) of one column of a per-sample table for one trial: of
        `attempt`, or of the trial's used attempt (tables without attempts: ilc_input)."""
        sql = f"SELECT idx, {column} FROM {table} WHERE plant_id = ? AND {key} = ?"
        args = [self.plant_id, trial]
        if table in ATTEMPT_TABLES:
            if attempt is None:
                sql += " AND " + USED
            else:
                sql += " AND attempt = ?"
                args.append(attempt)
        rows = self.query(sql + " ORDER BY idx", args)
        return [r[0] for r in rows], [nan_if_none(r[1]) for r in rows]

    def estimate_series(self, trial):
        """The whole-record estimate of a trial (trial_estimate), else the live one (estimate)."""
        idx, v = self.series("trial_estimate", "theta_a_hat", trial)
        if not idx:
            idx, v = self.series("estimate", "theta_a_hat", trial)
        return idx, v

    def ilc_iterations(self):
        return [r[0] for r in self.query(
            "SELECT DISTINCT iteration FROM ilc_input WHERE plant_id = ? ORDER BY iteration",
            (self.plant_id,))]

    def plant_trials(self):
        """The ILC trials' records of their used attempts (trial >= 0; the identification
        trial, -1, is left out)."""
        cols = ["trial", "attempt", "outcome", "start_ns", "end_ns", "missed_commands", "reason",
                "samples"]
        rows = self.query(f"SELECT {', '.join(cols)} FROM plant_trial WHERE plant_id = ? "
                          f"AND trial >= 0 AND {USED} ORDER BY trial", (self.plant_id,))
        return [dict(zip(cols, r)) for r in rows]

    def attempts(self, used=None):
        """Rows of the attempt table (trial, attempt, status, reason), by trial and attempt;
        used=False: only those that are not the used attempt of their trial."""
        sql = "SELECT trial, attempt, status, reason FROM attempt WHERE plant_id = ?"
        if used is False:
            sql += " AND status <> 'used'"
        elif used is True:
            sql += " AND status = 'used'"
        rows = self.query(sql + " ORDER BY trial, attempt", (self.plant_id,))
        return [dict(zip(["trial", "attempt", "status", "reason"], r)) for r in rows]


def iterations_to_converge(max_errors, tolerance=0.10):
    """The first k from which every later max|e_j| is within `tolerance` of the last one's.

    This is how the report's "converged after five iterations" is read here: from k on, the
    error no longer changes by more than 10 % of its final value.
    """
    if not max_errors:
        return None
    final = max_errors[-1]
    k = len(max_errors) - 1
    while k > 0 and abs(max_errors[k - 1] - final) <= tolerance * abs(final):
        k -= 1
    return k
