"""The results of a run as a control engineer looks at them: figures, report.html, CSV exports,
the estimator study and tools/lab's wiring of them.

Run by ctest (label report) as `/usr/bin/python3 test_report.py <TestCase>` with
FLEXARM_SOURCE_DIR, FLEXARM_BIN_DIR and FLEXARM_TEST_DOMAIN (190-199) in the environment. Every
case that needs a run makes a short one (flexarm-run --iterations 2, lockstep, its own DDS
domain) in a temporary folder; Attempts builds a run.db of repeated trials by hand, on the
recorder's own schema.
"""

import csv
import hashlib
import html.parser
import io
import json
import math
import os
import re
import shutil
import sqlite3
import struct
import subprocess
import sys
import tempfile
import unittest

SRC = os.environ["FLEXARM_SOURCE_DIR"]
BIN = os.environ["FLEXARM_BIN_DIR"]
DOMAIN = os.environ.get("FLEXARM_TEST_DOMAIN", "190")
PY = "/usr/bin/python3"
REPORT = os.path.join(SRC, "tools", "report")

FIGURES = ["fig3_validation.png", "fig4_bode.png", "fig5_reference.png",
           "fig6_arm_estimate.png", "fig7_convergence.png", "fig8_final_error.png",
           "fig_ilc_input.png", "fig_frequency_condition.png"]


def make_run(out, iterations=2, domain=DOMAIN, extra=()):
    p = subprocess.run([os.path.join(BIN, "flexarm-run"), "--bin-dir", BIN, "--root", SRC,
                        "--iterations", str(iterations), "--domain", domain, "--out", out,
                        "--timeout", "120", *extra], capture_output=True, text=True,
                       timeout=300)
    if p.returncode != 0:
        raise AssertionError(f"flexarm-run failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")


def report(folder):
    return subprocess.run([PY, os.path.join(REPORT, "report.py"), "--run", folder,
                           "--bin-dir", BIN], capture_output=True, text=True, timeout=300)


def draw(folder):
    p = subprocess.run([PY, os.path.join(REPORT, "figures.py"), "--run", folder, "--bin-dir",
                        BIN], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return p


def png_info(path):
    """(width, height) from the IHDR chunk; raises AssertionError if not a PNG."""
    with open(path, "rb") as f:
        head = f.read(33)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: no PNG signature"
    length, kind = struct.unpack(">I4s", head[8:16])
    assert kind == b"IHDR" and length == 13, f"{path}: first chunk is not IHDR"
    return struct.unpack(">II", head[16:24])


def check_png(test, path, min_w=400, min_h=300):
    w, h = png_info(path)
    test.assertTrue(min_w <= w <= 4000 and min_h <= h <= 8000, f"{path}: {w} x {h}")
    test.assertGreater(os.path.getsize(path), 10_000, path)
    # The whole file decodes and is not a blank canvas.
    import matplotlib.image
    img = matplotlib.image.imread(path)
    test.assertEqual(img.shape[:2], (h, w))
    test.assertGreater(float(img.std()), 0.01, f"{path}: blank image")


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def hashes(folder):
    d = os.path.join(folder, "figures")
    return {n: sha(os.path.join(d, n)) for n in FIGURES if os.path.exists(os.path.join(d, n))}


class RunFixture(unittest.TestCase):
    """A short real run, made once per test case class, reported once."""

    iterations = 2
    run_flags = ()

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="flexarm_report_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        make_run(cls.run_dir, cls.iterations, extra=cls.run_flags)
        cls.report = report(cls.run_dir)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def has_identification(self, folder=None):
        return os.path.isfile(os.path.join(folder or self.run_dir, "identification.json"))


class Figures(RunFixture):
    def test_report_exits_zero(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)

    def test_every_figure_is_a_sensible_png(self):
        for name in FIGURES:
            path = os.path.join(self.run_dir, "figures", name)
            if name == "fig3_validation.png" and not self.has_identification():
                self.assertFalse(os.path.exists(path), "Fig. 3 without identification")
                continue
            with self.subTest(figure=name):
                self.assertTrue(os.path.isfile(path), path)
                check_png(self, path)

    def test_no_figure_of_several_rigs_for_one(self):
        self.assertFalse(os.path.exists(os.path.join(self.run_dir, "figures",
                                                     "fig_rigs_convergence.png")))

    def test_figures_are_drawn_from_the_runs_data(self):
        base = os.path.join(self.tmp, "mutated")
        shutil.copytree(self.run_dir, base)
        draw(base)
        before = hashes(base)
        self.assertEqual(before, hashes(self.run_dir), "drawing again must give the same bytes")
        last = self.iterations

        def db_change(sql):
            con = sqlite3.connect(os.path.join(base, "run.db"))
            with con:
                n = con.execute(sql).rowcount
            con.close()
            self.assertGreater(n, 0, sql)

        # The services (and so the design the figures use) run on config_identified.yaml
        # after an identification, else on config.yaml.
        identified_cfg = os.path.join(base, "config_identified.yaml")
        cfg_file = identified_cfg if os.path.isfile(identified_cfg) else os.path.join(
            base, "config.yaml")

        def cfg_change(pattern, repl):
            p = cfg_file
            with open(p) as f:
                text = f.read()
            new = re.sub(pattern, repl, text, count=1)
            self.assertNotEqual(new, text, pattern)
            with open(p, "w") as f:
                f.write(new)

        changes = [
            ("fig6_arm_estimate.png", lambda: db_change(
                "UPDATE sensor SET theta_a_encoder = theta_a_encoder + 0.02 "
                "WHERE trial = 0 AND idx > 300")),
            ("fig7_convergence.png", lambda: db_change(
                "UPDATE trial SET max_error_encoder = max_error_encoder / 3 WHERE iteration = 1")),
            ("fig8_final_error.png", lambda: db_change(
                f"UPDATE sensor SET theta_a_encoder = theta_a_encoder - 0.01 "
                f"WHERE trial = {last} AND idx BETWEEN 100 AND 200")),
            ("fig_ilc_input.png", lambda: db_change(
                f"UPDATE ilc_input SET u = 2 * u WHERE iteration = {last}")),
            ("fig5_reference.png", lambda: cfg_change(r"final_angle: 1\.5", "final_angle: 1.2")),
            ("fig_frequency_condition.png",
             lambda: cfg_change(r"lambda: [0-9.e-]+", "lambda: 0.01")),
        ]
        if self.has_identification(base):
            # The true plant is simulator.model of config_identified.yaml.
            changes.append(("fig4_bode.png", lambda: cfg_change(
                r"(\n  model: \{Ja: [^,]*, k: )[0-9.]+", r"\g<1>30.0")))

            def ident_change():  # the measured validation half: identification.csv
                p = os.path.join(base, "identification.csv")
                with open(p) as f:
                    lines = f.read().splitlines()
                out = [lines[0]]
                for i, line in enumerate(lines[1:]):
                    t, u, y = line.split(",")
                    out.append(f"{t},{u},{float(y) + 0.5 * math.sin(0.01 * i)!r}")
                with open(p, "w") as f:
                    f.write("\n".join(out) + "\n")
            changes.insert(0, ("fig3_validation.png", ident_change))
        else:
            changes.append(("fig4_bode.png", lambda: cfg_change(
                r"\nsimulator:\n", "\nsimulator:\n  model: {k: 30.0}\n")))
        for name, change in changes:
            with self.subTest(figure=name):
                change()
                draw(base)
                after = hashes(base)
                self.assertNotEqual(after[name], before[name],
                                    f"{name} did not change with its data")
                before = after

    def test_report_html_is_self_contained_and_complete(self):
        path = os.path.join(self.run_dir, "report.html")
        with open(path, encoding="utf-8") as f:
            text = f.read()

        class Refs(html.parser.HTMLParser):
            def __init__(self):
                super().__init__()
                self.srcs, self.external = [], []

            def handle_starttag(self, tag, attrs):
                a = dict(attrs)
                if tag == "img":
                    self.srcs.append(a.get("src", ""))
                for k in ("src", "href"):
                    v = a.get(k)
                    if v and not v.startswith("data:") and not v.startswith("#"):
                        self.external.append((tag, v))

        refs = Refs()
        refs.feed(text)
        self.assertEqual(refs.external, [], "report.html must not reference other files")
        drawn = [n for n in FIGURES if os.path.exists(os.path.join(self.run_dir, "figures", n))]
        self.assertEqual(len(refs.srcs), len(drawn))
        import base64
        for src in refs.srcs:
            self.assertTrue(src.startswith("data:image/png;base64,"))
            self.assertEqual(base64.b64decode(src.split(",", 1)[1])[:8], b"\x89PNG\r\n\x1a\n")
        for heading in ("headline", "Identified parameters", "LQG feedback", "ILC",
                        "Convergence certificate", "Trials", "Loop timing", "Configuration",
                        "Provenance"):
            self.assertIn(heading, text)
        with open(os.path.join(self.run_dir, "config.yaml"), "rb") as f:
            self.assertIn(hashlib.sha256(f.read()).hexdigest(), text)
        with open(os.path.join(self.run_dir, "summary.json")) as f:
            summary = json.load(f)
        # The run's own numbers are in it: the last trial's max error, as the table prints it.
        last = summary["trials"][-1]["max_error_encoder"]
        self.assertIn(f"{last:.4g}", text)
        if not self.has_identification():
            self.assertIn("no identification", text)


class ManyRigs(RunFixture):
    """A run of two rigs (flexarm-run --plants 2): the overview figure of every rig's
    convergence, in report.html too, drawn from each rig's trial rows, and rig 1's own report
    in plants/1/."""

    run_flags = ("--plants", "2", "--skip-identify")

    def test_the_overview_of_every_rig_is_drawn(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        path = os.path.join(self.run_dir, "figures", "fig_rigs_convergence.png")
        self.assertTrue(os.path.isfile(path), self.report.stderr)
        check_png(self, path)
        with open(os.path.join(self.run_dir, "report.html"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("Every rig: max|e_k|", text)
        self.assertIn('alt="fig_rigs_convergence.png"', text)

    def test_the_overview_has_a_line_per_rig_with_its_trial_rows(self):
        sys.path.insert(0, REPORT)
        import figures
        from runio import Run
        run = Run(self.run_dir, BIN)
        self.assertEqual(run.plant_ids, [0, 1])
        fig = figures.fig_rigs_convergence(run)
        lines = fig.axes[0].get_lines()
        self.assertEqual([ln.get_label() for ln in lines], ["plant 0", "plant 1"])
        con = sqlite3.connect(os.path.join(self.run_dir, "run.db"))
        for p, ln in enumerate(lines):
            rows = con.execute("SELECT iteration, max_error_encoder FROM trial WHERE plant_id = ? "
                               "AND iteration >= 0 ORDER BY iteration", (p,)).fetchall()
            self.assertEqual(len(rows), self.iterations + 1)
            self.assertEqual(list(ln.get_xdata()), [r[0] for r in rows])
            self.assertEqual(list(ln.get_ydata()), [r[1] for r in rows])
        con.close()
        figures.plt.close(fig)


    def test_each_other_rig_has_its_own_report_of_its_own_rows(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        rig = os.path.join(self.run_dir, "plants", "1")
        with open(os.path.join(rig, "report.html"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("; plant 1.</p>", text)
        self.assertNotIn("<h2>Rigs</h2>", text)  # the list of rigs is in the first one's
        for name in FIGURES[1:]:  # no identification: no Fig. 3
            check_png(self, os.path.join(rig, "figures", name))
        self.assertFalse(os.path.exists(os.path.join(rig, "figures", "fig_rigs_convergence.png")))
        # Its trial table is rig 1's: its last trial's max error as the table prints it.
        con = sqlite3.connect(os.path.join(self.run_dir, "run.db"))
        (last,) = con.execute("SELECT max_error_encoder FROM trial WHERE plant_id = 1 "
                              "ORDER BY iteration DESC LIMIT 1").fetchone()
        con.close()
        self.assertIn(f"{last:.4g}", text)
        with open(os.path.join(self.run_dir, "report.html"), encoding="utf-8") as f:
            first = f.read()
        self.assertIn("<h2>Rigs</h2>", first)
        self.assertIn('<a href="plants/1/report.html">', first)
        sys.path.insert(0, REPORT)
        from runio import Run, RunError
        run = Run(self.run_dir, BIN)
        self.assertEqual(run.for_rig(1).summary()["trials"],
                         run.summary()["plants"][1]["trials"])
        with self.assertRaises(RunError):
            run.for_rig(7)


class SkipIdentify(RunFixture):
    """A run without identification: no Fig. 3, Fig. 4 of the configured model, and
    report.html says so."""

    run_flags = ("--skip-identify",)

    def test_fig3_omitted_and_said_so(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        self.assertFalse(self.has_identification())
        figs = os.path.join(self.run_dir, "figures")
        self.assertFalse(os.path.exists(os.path.join(figs, "fig3_validation.png")))
        for name in FIGURES[1:]:
            with self.subTest(figure=name):
                check_png(self, os.path.join(figs, name))
        with open(os.path.join(self.run_dir, "report.html"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("Fig. 3: measured and simulated motor angle on validation data: not drawn",
                      text)
        self.assertIn("made no identification", text)


class ReportHtmlChromium(RunFixture):
    def test_renders_in_headless_chromium(self):
        chromium = shutil.which("chromium")
        if not chromium:
            print("skipped: Debian's chromium is not installed (apt-get install chromium)")
            self.skipTest("Debian's chromium is not installed")
        page = "file://" + os.path.join(self.run_dir, "report.html")
        shot = os.path.join(self.tmp, "report.png")
        profile = tempfile.mkdtemp(prefix="chromium_", dir=self.tmp)
        flags = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                 "--enable-logging=stderr", "--v=0"]
        p = subprocess.run(flags + ["--window-size=1200,3000", f"--screenshot={shot}", page],
                           capture_output=True, text=True, timeout=180)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        for bad in ("net::ERR", "Uncaught", "Not allowed to load", "CONSOLE("):
            self.assertNotIn(bad, p.stderr, p.stderr[-3000:])
        self.assertEqual(png_info(shot), (1200, 3000))
        check_png(self, shot)
        dom = subprocess.run(flags + ["--dump-dom", page], capture_output=True, text=True,
                             timeout=180)
        self.assertEqual(dom.returncode, 0, dom.stderr[-3000:])
        drawn = [n for n in FIGURES if os.path.exists(os.path.join(self.run_dir, "figures", n))]
        self.assertEqual(dom.stdout.count("<img"), len(drawn))
        self.assertIn("Provenance", dom.stdout)


class Export(RunFixture):
    def export(self, *args):
        return subprocess.run([PY, os.path.join(REPORT, "export.py"), "--run", self.run_dir,
                               *args], capture_output=True, text=True, timeout=60)

    def db(self, sql, args=()):
        con = sqlite3.connect(os.path.join(self.run_dir, "run.db"))
        rows = con.execute(sql, args).fetchall()
        con.close()
        return rows

    def test_sensor_csv_equals_the_database(self):
        p = self.export("--topic", "flexarm/sensor", "--trial", "1", "--csv")
        self.assertEqual(p.returncode, 0, p.stderr)
        rows = list(csv.reader(io.StringIO(p.stdout)))
        self.assertEqual(rows[0], ["plant_id", "trial", "attempt", "idx", "t", "stamp_ns",
                                   "theta_m", "arm_acc", "theta_a_encoder"])
        want = self.db("SELECT plant_id, trial, attempt, idx, stamp_ns, theta_m, arm_acc, "
                       "theta_a_encoder FROM sensor WHERE trial = 1 AND attempt = (SELECT attempt "
                       "FROM trial WHERE iteration = 1) ORDER BY idx")
        self.assertEqual(len(rows) - 1, len(want))
        self.assertEqual(len(want), 376)  # N + 1 samples of a 6 s trial at 16 ms
        for got, w in zip(rows[1:], want):
            self.assertEqual([int(got[0]), int(got[1]), int(got[2]), int(got[3]), int(got[5])],
                             list(w[:5]))
            self.assertEqual(float(got[4]), w[3] * 0.016)
            self.assertEqual([float(v) for v in got[6:]], list(w[5:]))  # exact round trip

    def test_ilc_input_and_trial_tables(self):
        p = self.export("--topic", "ilc_input", "--trial", "2", "--csv")
        self.assertEqual(p.returncode, 0, p.stderr)
        rows = list(csv.DictReader(io.StringIO(p.stdout)))
        want = self.db("SELECT idx, u FROM ilc_input WHERE iteration = 2 ORDER BY idx")
        self.assertEqual([(int(r["idx"]), float(r["u"])) for r in rows], want)
        p = self.export("--topic", "trial", "--csv")
        rows = list(csv.DictReader(io.StringIO(p.stdout)))
        want = self.db("SELECT iteration, ratio FROM trial ORDER BY iteration")
        self.assertEqual([(int(r["iteration"]), float(r["ratio"])) for r in rows], want)

    def test_out_file(self):
        out = os.path.join(self.tmp, "cmd.csv")
        p = self.export("--topic", "command", "--trial", "0", "--csv", "--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(p.stdout, "")
        with open(out) as f:
            lines = f.read().splitlines()
        self.assertTrue(lines[0].startswith(
            "plant_id,trial,attempt,idx,t,sensor_stamp_ns,u_fb,u_ilc,u"))
        self.assertEqual(len(lines) - 1, 375)  # a command for t = 0 .. N-1

    def test_bad_arguments_are_named(self):
        for args, named in ((["--topic", "flexarm/nope", "--csv"], "--topic"),
                            (["--topic", "sensor", "--trial", "99", "--csv"], "--trial"),
                            (["--topic", "status", "--trial", "0", "--csv"], "--trial"),
                            (["--topic", "sensor"], "--csv")):
            with self.subTest(args=args):
                p = self.export(*args)
                self.assertEqual(p.returncode, 2)
                self.assertIn(named, p.stderr)
        p = subprocess.run([PY, os.path.join(REPORT, "export.py"), "--run",
                            os.path.join(self.tmp, "absent"), "--topic", "sensor", "--csv"],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--run", p.stderr)

    def test_through_tools_lab(self):
        p = subprocess.run([os.path.join(SRC, "tools", "lab"), "export", "--run", self.run_dir,
                            "--topic", "flexarm/arm_estimate", "--trial", "0", "--csv"],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        lines = p.stdout.splitlines()
        self.assertEqual(lines[0], "plant_id,trial,attempt,idx,t,theta_a_hat")
        self.assertEqual(len(lines) - 1, len(self.db(
            "SELECT 1 FROM estimate WHERE trial = 0 AND (plant_id, trial, attempt) IN "
            "(SELECT plant_id, trial, attempt FROM attempt WHERE status = 'used')")))


def recorder_schema():
    """The CREATE TABLE statements of run.db, as the recorder has them (run_schema.cpp)."""
    with open(os.path.join(SRC, "services", "recorder_db", "run_schema.cpp")) as f:
        text = f.read()
    m = re.search(r'R"sql\((.*?)\)sql"', text, re.S)
    assert m, "run_schema.cpp: no R\"sql( ... )sql\" schema"
    return m.group(1)


class Attempts(unittest.TestCase):
    """Readers of run.db select each trial's used attempt; the others are listed, exported on
    request, and named in report.html. A run of N = 10 samples, T = 0.1 s, trials 0 .. 2:
      trial 0  attempt 1 used
      trial 1  attempt 1 aborted after 4 samples ("command timeout"), attempt 2 used
      trial 2  attempt 1 completed but replaced (the learner refused it), attempt 2 used
    theta_m(t) = 10 trial + attempt + 0.01 t tells every attempt's rows apart."""

    N = 10

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="flexarm_attempts_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        os.makedirs(cls.run_dir)
        cls.db_path = os.path.join(cls.run_dir, "run.db")
        con = sqlite3.connect(cls.db_path)
        con.executescript(recorder_schema())
        for k, v in (("sample_time", "0.10000000000000001"), ("samples", str(cls.N)),
                     ("plant_ids", "0")):
            con.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (k, v))
        attempts = [(0, 1, "used", "", cls.N + 1), (1, 1, "aborted", "command timeout", 4),
                    (1, 2, "used", "", cls.N + 1), (2, 1, "completed", "", cls.N + 1),
                    (2, 2, "used", "", cls.N + 1)]
        for trial, attempt, status, reason, samples in attempts:
            con.execute("INSERT INTO attempt VALUES (0, ?, ?, ?, ?)",
                        (trial, attempt, status, reason))
            outcome = "aborted" if status == "aborted" else "completed"
            con.execute("INSERT INTO plant_trial VALUES (0, ?, ?, ?, ?, ?, ?, ?, ?)",
                        (trial, attempt, outcome, 1000 * attempt, 2000 * attempt, attempt, reason,
                         samples))
            for t in range(samples):
                theta = 10 * trial + attempt + 0.01 * t
                con.execute("INSERT INTO sensor VALUES (0, ?, ?, ?, ?, ?, 0.0, ?)",
                            (trial, attempt, t, 5000 + t, theta, theta))
                if t < samples - 1:
                    con.execute("INSERT INTO command VALUES (0, ?, ?, ?, ?, 0.5, 0.0, 0.5)",
                                (trial, attempt, t, 5000 + t))
                    con.execute("INSERT INTO applied_input VALUES (0, ?, ?, ?, ?)",
                                (trial, attempt, t, float(attempt)))
            con.execute("INSERT INTO control VALUES (?, 0, ?, ?, 'start', ?, 'learning', ?)",
                        (100 * trial + attempt, trial, attempt, cls.N, trial))
            if status != "aborted":
                con.execute("INSERT INTO estimate_trial VALUES (0, ?, ?, 'accelerometer', ?, 0, "
                            "'')", (trial, attempt, cls.N + 1))
                for t in range(cls.N + 1):
                    con.execute("INSERT INTO trial_estimate VALUES (0, ?, ?, ?, ?)",
                                (trial, attempt, t, 0.5 * attempt))
            if status == "used":
                con.execute("INSERT INTO trial VALUES (0, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                            (trial, attempt, 1000 * attempt, 2000 * attempt, cls.N,
                             0.1 / (trial + 1), 0.2, 0.05, 0.06, 1.0 / (trial + 1)))
        con.execute("INSERT INTO control VALUES (999, 0, 2, 0, 'experiment_done', ?, 'learning', "
                    "2)", (cls.N,))
        con.commit()
        con.close()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def export(self, *args):
        p = subprocess.run([PY, os.path.join(REPORT, "export.py"), "--run", self.run_dir,
                            "--csv", *args], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        return list(csv.DictReader(io.StringIO(p.stdout)))

    def test_readers_keep_learning_and_adjoint_trials_apart(self):
        """control.purpose and .iteration (schema 3) say what each trial was for: with trial 1
        an adjoint trial of iteration 0 (the model_free law), the learning trials are 0 and 2,
        iterations 0 and 1; a run without them (every command 'learning', iteration = trial)
        has learning trials only."""
        sys.path.insert(0, REPORT)
        import runio  # noqa: E402
        tmp = tempfile.mkdtemp(prefix="flexarm_adjoint_")
        try:
            shutil.copytree(self.run_dir, os.path.join(tmp, "run"))
            run = runio.Run(os.path.join(tmp, "run"))
            self.assertEqual([(t["trial"], t["iteration"]) for t in run.trials()],
                             [(0, 0), (1, 1), (2, 2)])
            self.assertEqual(run.trials("adjoint"), [])
            run.db.close()
            con = sqlite3.connect(os.path.join(tmp, "run", "run.db"))
            con.execute("UPDATE control SET purpose = 'adjoint', iteration = 0 WHERE trial = 1")
            con.execute("UPDATE control SET iteration = 1 WHERE trial = 2")
            con.commit()
            con.close()
            run = runio.Run(os.path.join(tmp, "run"))
            self.assertEqual([(t["trial"], t["iteration"], t["purpose"]) for t in run.trials()],
                             [(0, 0, "learning"), (2, 1, "learning")])
            self.assertEqual([(t["trial"], t["iteration"]) for t in run.trials("adjoint")],
                             [(1, 0)])
            self.assertEqual(len(run.trials(None)), 3)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_export_writes_the_used_attempts_unless_asked_for_all(self):
        rows = self.export("--topic", "flexarm/sensor", "--trial", "1")
        self.assertEqual(list(rows[0].keys()), ["plant_id", "trial", "attempt", "idx", "t",
                                                "stamp_ns", "theta_m", "arm_acc",
                                                "theta_a_encoder"])
        self.assertEqual(len(rows), self.N + 1)
        self.assertEqual({r["attempt"] for r in rows}, {"2"})
        self.assertEqual(float(rows[3]["theta_m"]), 12.03)
        rows = self.export("--topic", "sensor", "--trial", "1", "--all-attempts")
        self.assertEqual([(r["attempt"], r["idx"]) for r in rows][:5],
                         [("1", "0"), ("1", "1"), ("1", "2"), ("1", "3"), ("2", "0")])
        self.assertEqual(len(rows), 4 + self.N + 1)
        # Every table with attempts: the used attempts by default, all with --all-attempts.
        for topic, per_attempt in (("command", self.N), ("applied_input", self.N),
                                   ("plant_trial", 1), ("estimate_trial", 1),
                                   ("trial_estimate", self.N + 1)):
            with self.subTest(topic=topic):
                used = self.export("--topic", topic, "--trial", "2")
                self.assertEqual(len(used), per_attempt)
                self.assertEqual({r["attempt"] for r in used}, {"2"})
                self.assertEqual(len(self.export("--topic", topic, "--trial", "2",
                                                 "--all-attempts")), 2 * per_attempt)

    def test_export_of_attempts_controls_and_trials(self):
        rows = self.export("--topic", "attempt")
        self.assertEqual([(r["trial"], r["attempt"], r["status"], r["reason"]) for r in rows],
                         [("0", "1", "used", ""), ("1", "1", "aborted", "command timeout"),
                          ("1", "2", "used", ""), ("2", "1", "completed", ""),
                          ("2", "2", "used", "")])
        # The controls of the used attempts, and those of no attempt (experiment_done).
        rows = self.export("--topic", "flexarm/trial_control")
        self.assertEqual([(r["trial"], r["attempt"], r["command"]) for r in rows],
                         [("0", "1", "start"), ("1", "2", "start"), ("2", "2", "start"),
                          ("2", "0", "experiment_done")])
        # The purpose and the learning iteration of each (schema 3; a gradient-law run: every
        # trial is the learning trial of its own number).
        self.assertEqual([(r["purpose"], r["iteration"]) for r in rows[:3]],
                         [("learning", "0"), ("learning", "1"), ("learning", "2")])
        self.assertEqual(len(self.export("--topic", "trial_control", "--all-attempts")), 6)
        rows = self.export("--topic", "trial")
        self.assertEqual(list(rows[0].keys())[:3], ["plant_id", "iteration", "attempt"])
        self.assertEqual([r["attempt"] for r in rows], ["1", "2", "2"])

    def test_readers_select_the_used_attempt(self):
        sys.path.insert(0, REPORT)
        import runio
        run = runio.Run(self.run_dir, bin_dir=os.path.join(self.tmp, "no-bin"))
        idx, theta = run.series("sensor", "theta_m", 1)
        self.assertEqual(idx, list(range(self.N + 1)))
        self.assertEqual(theta[0], 12.0)
        idx, theta = run.series("sensor", "theta_m", 1, attempt=1)
        self.assertEqual((idx, theta[0]), ([0, 1, 2, 3], 11.0))
        self.assertEqual(run.series("applied_input", "u", 2)[1], [2.0] * self.N)
        self.assertEqual(run.estimate_series(2)[1], [1.0] * (self.N + 1))
        self.assertEqual([(p["trial"], p["attempt"], p["outcome"]) for p in run.plant_trials()],
                         [(0, 1, "completed"), (1, 2, "completed"), (2, 2, "completed")])
        self.assertEqual([t["attempt"] for t in run.trials()], [1, 2, 2])
        self.assertEqual([(a["trial"], a["attempt"], a["status"])
                          for a in run.attempts(used=False)],
                         [(1, 1, "aborted"), (2, 1, "completed")])

    def test_report_lists_the_attempts_not_used(self):
        p = subprocess.run([PY, os.path.join(REPORT, "report.py"), "--run", self.run_dir,
                            "--bin-dir", os.path.join(self.tmp, "no-bin")],
                           capture_output=True, text=True, timeout=300)
        # No flexarm-design in --bin-dir: figures that need the design are missing (exit 1),
        # the report is written.
        self.assertIn(p.returncode, (0, 1), p.stderr)
        with open(os.path.join(self.run_dir, "report.html"), encoding="utf-8") as f:
            text = f.read()
        section = text[text.index("<h2>Attempts</h2>"):]
        section = section[:section.index("<h2>", 4)]
        self.assertIn("2 attempts not used", section)
        for cells in (("1", "1", "aborted", "command timeout"), ("2", "1", "completed")):
            self.assertRegex(section, r"\s*".join(f"<td[^>]*>{re.escape(c)}</td>" for c in cells))
        self.assertNotIn("used</td>", section)

    def test_report_says_when_no_trial_was_repeated(self):
        sys.path.insert(0, REPORT)
        import report as report_module
        import runio
        one = os.path.join(self.tmp, "once")
        shutil.copytree(self.run_dir, one)
        con = sqlite3.connect(os.path.join(one, "run.db"))
        with con:
            con.execute("DELETE FROM attempt WHERE status <> 'used'")
        con.close()
        html_text = report_module.section_attempts(runio.Run(one))
        self.assertIn("No trial was repeated", html_text)
        self.assertNotIn("<table>", html_text)

    def test_a_database_of_another_schema_is_refused(self):
        old = os.path.join(self.tmp, "old")
        os.makedirs(old)
        con = sqlite3.connect(os.path.join(old, "run.db"))
        con.executescript("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT);"
                          "INSERT INTO meta VALUES ('schema_version', '1');"
                          "INSERT INTO meta VALUES ('sample_time', '0.1');"
                          "INSERT INTO meta VALUES ('samples', '10');")
        con.close()
        p = subprocess.run([PY, os.path.join(REPORT, "report.py"), "--run", old],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 2)
        self.assertIn("schema_version 1", p.stderr)
        p = subprocess.run([PY, os.path.join(REPORT, "export.py"), "--run", old, "--topic",
                            "sensor", "--csv"], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--run", p.stderr)
        self.assertIn("schema_version 1", p.stderr)


class LabRun(unittest.TestCase):
    """tools/lab run leaves the figures and report.html in the results folder."""

    def test_lab_run_writes_the_report(self):
        tmp = tempfile.mkdtemp(prefix="flexarm_labrun_")
        try:
            out = os.path.join(tmp, "run")
            env = dict(os.environ, FLEXARM_BUILD_DIR=os.path.dirname(BIN), FLEXARM_JOBS="1")
            p = subprocess.run([os.path.join(SRC, "tools", "lab"), "run", "--iterations", "1",
                                "--domain", DOMAIN, "--out", out, "--timeout", "120"],
                               capture_output=True, text=True, env=env, timeout=600)
            self.assertEqual(p.returncode, 0, p.stdout[-2000:] + p.stderr[-3000:])
            self.assertTrue(os.path.isfile(os.path.join(out, "report.html")))
            for name in FIGURES[1:]:
                check_png(self, os.path.join(out, "figures", name))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class Study(unittest.TestCase):
    def test_study_writes_json_figure_and_verdict(self):
        tmp = tempfile.mkdtemp(prefix="flexarm_study_")
        try:
            p = subprocess.run([PY, os.path.join(REPORT, "study.py"), "--bin-dir", BIN,
                                "--iterations", "2", "--out", tmp],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(os.path.join(tmp, "study.json")) as f:
                study = json.load(f)
            self.assertEqual(study["iterations"], 2)
            self.assertEqual(sorted(study["ja_k_sweep"]), ["accelerometer", "kalman", "model"])
            errors = [c["ja_over_k_error"] for c in study["ja_k_sweep"]["accelerometer"]]
            self.assertEqual(min(errors), -0.5)
            self.assertEqual(max(errors), 0.5)
            r2 = [c["R2"] for c in study["r2_sweep"][0]["cases"]]
            self.assertGreaterEqual(math.log10(max(r2) / min(r2)), 6)  # decades
            self.assertIn(study["claim_holds"], (True, False))
            verdict = "claim holds" if study["claim_holds"] else "claim does not hold"
            self.assertIn(verdict, p.stdout)
            with open(os.path.join(tmp, "verdict.txt")) as f:
                self.assertIn(verdict, f.read())
            check_png(self, os.path.join(tmp, "fig_estimator_study.png"))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class CompareLaws(unittest.TestCase):
    def test_compare_laws_writes_json_figures_and_table(self):
        tmp = tempfile.mkdtemp(prefix="flexarm_compare_")
        try:
            script = os.path.join(REPORT, "compare_laws.py")
            p = subprocess.run([PY, script, "--bin-dir", BIN, "--iterations", "3",
                                "--scales", "0.5,1.5", "--out", tmp],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(os.path.join(tmp, "compare_laws.json")) as f:
                result = json.load(f)
            self.assertEqual([law["law"] for law in result["laws"]],
                             ["norm_optimal", "heuristic", "gradient", "constrained",
                              "model_free"])
            # model_free: 2 K + 1 trials, and the step the comparison gave it, said so.
            self.assertEqual(result["laws"][4]["trials_used"], 7)
            self.assertIn("model_free: step 144.5", p.stdout)
            for law in result["laws"]:
                for key in ("converged", "iterations_to_converge", "final_ratio", "final_rms",
                            "max_abs_u", "trials_used", "mismatch"):
                    self.assertIn(key, law)
                self.assertEqual([m["scale"] for m in law["mismatch"]], [0.5, 1.5])
                self.assertIn(law["law"], p.stdout)
            check_png(self, os.path.join(tmp, "fig_laws_convergence.png"))
            check_png(self, os.path.join(tmp, "fig_laws_mismatch.png"))
            # --json: the JSON alone on stdout.
            p = subprocess.run([PY, script, "--bin-dir", BIN, "--iterations", "1",
                                "--laws", "gradient", "--scales", "1", "--json", "--out", tmp],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertEqual([law["law"] for law in json.loads(p.stdout)["laws"]], ["gradient"])
            # A bad option: the tool's exit status 2, naming it.
            p = subprocess.run([PY, script, "--bin-dir", BIN, "--laws", "newton", "--out", tmp],
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(p.returncode, 2)
            self.assertIn("newton", p.stderr)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
