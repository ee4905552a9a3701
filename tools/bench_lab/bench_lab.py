"""What a lab of N rigs costs: flexarm-run --plants N for each N, with simple discovery and with
the Fast DDS discovery server, and one line (or JSON object) per run.

    bench_lab.py --bin-dir BUILD/bin --root SOURCE --plants 1,2,4 [--iterations K]
                 [--discovery simple|server|both] [--shared-roles LIST] [--identify]
                 [--domain D] [--out DIR] [--json] [--plot PNG]

--shared-roles is flexarm-run's (default estimator,controller,supervisor; none: one process
per role and rig). Simple discovery takes the runs whose participants fit the loopback
profile's 32 ids (participants_of); larger ones run with the discovery server only. Each run is a real flexarm-run (lockstep, --skip-identify unless --identify) into
OUT/<discovery>-<N>/ on DDS domain D, with the loopback participant profile (simple discovery)
or flexarm_discovery_client against a fast-discovery-server this script starts on 127.0.0.1
(every UDP transport whitelisted to 127.0.0.1: FLEXARM_INTERFACE). Per run, from its
summary.json, run.db and the learner's log (docs/many-rigs.md#what-a-lab-costs):

  plants, discovery, shared_roles, completed, wall_s, discovery_s, trial_rounds_per_s, learner_p50_ms,
  learner_p99_ms, recorder_lag_p50_ms, recorder_lag_ms (p99), recorder_rows_per_s,
  cpu_s (per process kind), rss_mb (per kind, the largest), rss_mb_total, participants,
  worst_final_ratio, and from the kernel's counters of the loopback interface and of UDP
  (/proc/net/dev, /proc/net/snmp; the whole host's, so other traffic meanwhile counts too):
  udp_bytes and udp_datagrams sent over the loopback during the run, udp_bytes_per_trial
  (over the trials of every rig), udp_dropped (datagrams a full socket dropped). That is what
  goes over UDP: the recorder's live samples (--udp-only), discovery, statuses and records to
  the recorder; what goes through shared memory no counter sees.

Exit status 0 when every run completed, 1 when one did not (its line says so), 2 on a bad
command line or a run folder that cannot be read.
"""

import argparse
import json
import math
import os
import re
import socket
import sqlite3
import subprocess
import sys
import time

# "published U(3) for plant 1: 0.412 ms after receipt of the second record..." (learner_node.cpp)
PUBLISHED = re.compile(r"published U\(\d+\) for plant \d+: ([0-9.]+) ms after receipt")
LAG = re.compile(r"p50=([0-9.]+),p99=([0-9.]+),max=([0-9.]+),samples=(\d+)")
ROW_TABLES = ("sensor", "command", "estimate", "applied_input")
# flexarm-run: simple discovery on the loopback reaches 32 participant ids.
SIMPLE_PARTICIPANTS = 32
SHAREABLE = ("plant", "estimator", "controller", "supervisor")


def loopback_counters():
    """(bytes, datagrams) sent on the loopback interface, and UDP datagrams a full socket
    dropped (RcvbufErrors), so far; None where the kernel does not say."""
    sent = None
    try:
        with open("/proc/net/dev") as f:
            for line in f:
                name, _, rest = line.partition(":")
                if name.strip() == "lo":
                    fields = rest.split()
                    sent = (int(fields[8]), int(fields[9]))  # transmit bytes, packets
    except (OSError, ValueError, IndexError):
        sent = None
    dropped = None
    try:
        with open("/proc/net/snmp") as f:
            udp = [line.split() for line in f if line.startswith("Udp:")]
        if len(udp) >= 2 and "RcvbufErrors" in udp[0]:
            dropped = int(udp[1][udp[0].index("RcvbufErrors")])
    except (OSError, ValueError, IndexError):
        dropped = None
    return sent, dropped


def traffic(before, after, trials):
    """The udp_* keys of a run from loopback_counters() before and after it."""
    (sent0, drop0), (sent1, drop1) = before, after
    m = {"udp_bytes": None, "udp_datagrams": None, "udp_bytes_per_trial": None,
         "udp_dropped": None}
    if sent0 and sent1:
        m["udp_bytes"] = sent1[0] - sent0[0]
        m["udp_datagrams"] = sent1[1] - sent0[1]
        m["udp_bytes_per_trial"] = round(m["udp_bytes"] / trials) if trials else None
    if drop0 is not None and drop1 is not None:
        m["udp_dropped"] = drop1 - drop0
    return m


def participants_of(n, shared_roles, identify=False):
    """The participants flexarm-run counts for N rigs (main.cpp): alive at once, the plants,
    estimators, controllers and supervisors (one process per rig, or one for all of a shared
    role), learner and recorder; while identifying, the plants, an identifier per rig and
    the recorder."""
    procs = {role: 1 if n > 1 and role in shared_roles else n for role in SHAREABLE}
    learning = sum(procs.values()) + 2
    return max(learning, procs["plant"] + n + 1) if identify else learning


class BenchError(Exception):
    """A run whose results cannot be read; the message names the file."""


def nearest_rank(values, p):
    """The nearest-rank p-th percentile (services/node/percentile.hpp); None when empty."""
    if not values:
        return None
    ordered = sorted(values)
    rank = min(max(1, math.ceil(p * len(ordered) / 100)), len(ordered))
    return ordered[rank - 1]


def kind_of(name):
    """The process kind of a process name: "controller-3" -> "controller"."""
    return re.sub(r"-\d+$", "", name)


def parse_plants(text):
    try:
        plants = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--plants: '{text}' is not a comma-separated list of "
                                         "integers, e.g. 1,2,4")
    if not plants or any(p < 1 for p in plants):
        raise argparse.ArgumentTypeError(f"--plants: '{text}': every N must be at least 1")
    return plants


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(root, port, log_path):
    """fast-discovery-server on 127.0.0.1:port (deploy/profiles/discovery_server.xml)."""
    profile = os.path.join(root, "deploy", "profiles", "discovery_server.xml")
    log = open(log_path, "w")
    proc = subprocess.Popen(["fast-discovery-server", "-x", f"flexarm_discovery_server@{profile}",
                             "-l", "127.0.0.1", "-p", str(port)],
                            stdout=log, stderr=subprocess.STDOUT)
    time.sleep(0.5)
    if proc.poll() is not None:
        log.close()
        raise BenchError(f"fast-discovery-server did not start: {open(log_path).read().strip()}")
    return proc, log


def measure(out):
    """The metrics of one finished run folder."""
    summary_path = os.path.join(out, "summary.json")
    try:
        with open(summary_path) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        raise BenchError(f"{summary_path}: {e}")
    rigs = s.get("plants") or [{"plant_id": 0, "trials": s.get("trials", []),
                                "final_ratio": s.get("final_ratio")}]
    wall = s.get("elapsed_s") or 0.0
    trials = sum(len(r.get("trials", [])) for r in rigs)
    m = {"completed": bool(s.get("completed")), "wall_s": round(wall, 3),
         "discovery_s": s.get("discovery_s"),
         "trial_rounds_per_s": round(trials / wall, 3) if wall > 0 else None,
         "participants": s.get("participants"), "trials": trials}
    ratios = [r.get("final_ratio") for r in rigs if r.get("final_ratio") is not None]
    m["worst_final_ratio"] = max(ratios) if ratios else None

    learner_ms = []
    log_path = os.path.join(out, "logs", "learner.log")
    try:
        with open(log_path, errors="replace") as f:
            learner_ms = [float(x) for x in PUBLISHED.findall(f.read())]
    except OSError as e:
        raise BenchError(f"{log_path}: {e}")
    m["learner_p50_ms"] = nearest_rank(learner_ms, 50)
    m["learner_p99_ms"] = nearest_rank(learner_ms, 99)
    m["learner_updates"] = len(learner_ms)

    db_path = os.path.join(out, "run.db")
    try:
        db = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
        lag = db.execute("SELECT value FROM meta WHERE key = 'recorder_lag_ms'").fetchone()
        rows = sum(db.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0] for t in ROW_TABLES)
        db.close()
    except sqlite3.Error as e:
        raise BenchError(f"{db_path}: {e}")
    parsed = LAG.fullmatch(lag[0]) if lag else None
    m["recorder_lag_p50_ms"] = float(parsed.group(1)) if parsed else None
    m["recorder_lag_ms"] = float(parsed.group(2)) if parsed else None
    m["recorder_rows_per_s"] = round(rows / wall, 1) if wall > 0 else None

    cpu, rss = {}, {}
    for p in s.get("processes", []):
        k = kind_of(p["name"])
        cpu[k] = round(cpu.get(k, 0.0) + p["cpu_s"], 3)
        rss[k] = round(max(rss.get(k, 0.0), p["max_rss_mb"]), 1)
    m["cpu_s"] = cpu
    m["cpu_s_total"] = round(sum(cpu.values()), 3)
    m["rss_mb"] = rss
    m["rss_mb_total"] = round(sum(p["max_rss_mb"] for p in s.get("processes", [])), 1)
    return m


def run_one(args, n, discovery):
    out = os.path.join(args.out, f"{discovery}-{n}")
    os.makedirs(out, exist_ok=True)
    cmd = [os.path.join(args.bin_dir, "flexarm-run"), "--bin-dir", args.bin_dir, "--root",
           args.root, "--domain", str(args.domain), "--out", out, "--plants", str(n),
           "--iterations", str(args.iterations), "--timeout", str(args.timeout),
           "--shared-roles", ",".join(args.shared_roles) or "none"]
    if not args.identify:
        cmd.append("--skip-identify")
    env = dict(os.environ)
    server = None
    if discovery == "server":
        port = free_port()
        server = start_server(args.root, port, os.path.join(out, "discovery_server.log"))
        cmd += ["--participant-profile", "flexarm_discovery_client"]
        env["FLEXARM_DISCOVERY_SERVER"] = f"127.0.0.1:{port}"
        env["FLEXARM_INTERFACE"] = "127.0.0.1"
    before = loopback_counters()
    try:
        with open(os.path.join(out, "flexarm-run.out"), "w") as log:
            status = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
        after = loopback_counters()
    finally:
        if server:
            server[0].terminate()
            server[0].wait(timeout=10)
            server[1].close()
    m = {"plants": n, "discovery": discovery, "shared_roles": list(args.shared_roles),
         "status": status}
    m.update(measure(out))
    m.update(traffic(before, after, m.pop("trials")))
    m["out"] = out
    return m


def table(runs):
    head = ("plants", "discovery", "wall_s", "discovery_s", "rounds/s", "learner_p99_ms",
            "lag_p99_ms", "rows/s", "cpu_s", "rss_mb", "participants", "udp_kB/trial",
            "worst_ratio", "done")
    fmt = lambda v, spec: "-" if v is None else spec % v
    rows = [head]
    for r in runs:
        rows.append((
            str(r["plants"]), r["discovery"], fmt(r["wall_s"], "%.2f"),
            fmt(r["discovery_s"], "%.2f"), fmt(r["trial_rounds_per_s"], "%.2f"),
            fmt(r["learner_p99_ms"], "%.3f"), fmt(r["recorder_lag_ms"], "%.2f"),
            fmt(r["recorder_rows_per_s"], "%.0f"), fmt(r["cpu_s_total"], "%.1f"),
            fmt(r["rss_mb_total"], "%.0f"), fmt(r["participants"], "%d"),
            fmt(None if r["udp_bytes_per_trial"] is None else r["udp_bytes_per_trial"] / 1e3,
                "%.0f"),
            fmt(None if r["worst_final_ratio"] is None else 100 * r["worst_final_ratio"], "%.2f%%"),
            "yes" if r["completed"] else "NO"))
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows)


def plot(runs, path):
    """Three panels against N: wall time, CPU seconds (all processes), peak RSS summed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for mode, style in (("simple", "o-"), ("server", "s--")):
        rs = [r for r in runs if r["discovery"] == mode]
        if not rs:
            continue
        n = [r["plants"] for r in rs]
        label = "simple discovery" if mode == "simple" else "discovery server"
        axes[0].plot(n, [r["wall_s"] for r in rs], style, label=label)
        axes[1].plot(n, [r["cpu_s_total"] for r in rs], style, label=label)
        axes[2].plot(n, [r["rss_mb_total"] for r in rs], style, label=label)
    for ax, title in zip(axes, ("wall time [s]", "CPU time, all processes [s]",
                                "peak RSS, summed [MiB]")):
        ax.set_xlabel("rigs N")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bin-dir", required=True)
    p.add_argument("--root", required=True)
    p.add_argument("--plants", type=parse_plants, default=[1, 2, 4])
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--discovery", choices=("simple", "server", "both"), default="both")
    p.add_argument("--identify", action="store_true", help="identify every rig first")
    p.add_argument("--domain", type=int, default=226)
    p.add_argument("--timeout", type=float, default=600.0)
    p.add_argument("--out", default=None, help="run folders (default BUILD/bench_lab)")
    p.add_argument("--shared-roles", default="estimator,controller,supervisor",
                   help="flexarm-run --shared-roles: roles run as one process for every rig "
                        "('none': one process per role and rig)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="wall time, CPU time and memory against N, one line per discovery")
    args = p.parse_args(argv)
    if args.iterations < 0:
        p.error(f"--iterations: {args.iterations} must be >= 0")
    if not 0 <= args.domain <= 232:
        p.error(f"--domain: {args.domain} must be within 0 .. 232")
    args.bin_dir = os.path.abspath(args.bin_dir)
    args.root = os.path.abspath(args.root)
    args.out = os.path.abspath(args.out or os.path.join(args.bin_dir, "..", "bench_lab"))
    args.shared_roles = [] if args.shared_roles == "none" else args.shared_roles.split(",")
    for role in args.shared_roles:
        if role not in SHAREABLE:
            p.error(f"--shared-roles: '{role}' is not one of {', '.join(SHAREABLE)} (or 'none')")
    modes = ("simple", "server") if args.discovery == "both" else (args.discovery,)
    runs = []
    try:
        for n in args.plants:
            for mode in modes:
                wanted = participants_of(n, args.shared_roles, args.identify)
                if mode == "simple" and wanted > SIMPLE_PARTICIPANTS:
                    print(f"[bench-lab] {n} rigs: not with simple discovery "
                          f"({wanted} participants, "
                          f"{SIMPLE_PARTICIPANTS} ids)", file=sys.stderr)
                    continue
                print(f"[bench-lab] {n} rig(s), {mode} discovery ...", file=sys.stderr, flush=True)
                runs.append(run_one(args, n, mode))
    except BenchError as e:
        print(f"bench-lab: {e}", file=sys.stderr)
        return 2
    if args.plot:
        plot(runs, args.plot)
    if args.json:
        json.dump({"iterations": args.iterations, "identify": args.identify, "runs": runs},
                  sys.stdout, indent=2)
        print()
    else:
        print(table(runs))
    return 0 if all(r["completed"] for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
