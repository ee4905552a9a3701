"""tools/lab's documents on stdout: every command that writes a document there (--json, export
--csv without --out) writes nothing else there; tools/lab's own output (packages, CMake, the
build, even `ninja: no work to do.`) goes to stderr.

Run by ctest as `/usr/bin/python3 lab_stdout_test.py` with FLEXARM_SOURCE_DIR, FLEXARM_BUILD_DIR
(the build folder tools/lab uses, already built), FLEXARM_TEST_DOMAIN (the run) and
FLEXARM_MONITOR_DOMAIN (an empty domain for the monitor) in the environment, and
FLEXARM_BENCHMARKS=1 when flexarm-bench is built. Every command goes through tools/lab, not
the binary; the run whose identification record and database they read is made once with
flexarm-run (--iterations 1, lockstep).
"""

import csv
import io
import json
import os
import shutil
import subprocess
import tempfile
import unittest

SRC = os.environ["FLEXARM_SOURCE_DIR"]
BUILD = os.environ["FLEXARM_BUILD_DIR"]
BIN = os.path.join(BUILD, "bin")
DOMAIN = os.environ["FLEXARM_TEST_DOMAIN"]
MONITOR_DOMAIN = os.environ["FLEXARM_MONITOR_DOMAIN"]
LAB = os.path.join(SRC, "tools", "lab")
ITERATIONS = 1


def lab(*args, timeout=300):
    env = dict(os.environ, FLEXARM_BUILD_DIR=BUILD, FLEXARM_JOBS="1")
    return subprocess.run([LAB, *args], capture_output=True, text=True, env=env,
                          timeout=timeout)


class LabStdout(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="flexarm_lab_stdout_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        p = subprocess.run([os.path.join(BIN, "flexarm-run"), "--bin-dir", BIN, "--root", SRC,
                            "--iterations", str(ITERATIONS), "--domain", DOMAIN, "--out",
                            cls.run_dir, "--timeout", "120"],
                           capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            raise AssertionError(f"flexarm-run failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def one_json_document(self, p):
        """stdout of `p` is exactly one JSON document (whitespace around it allowed)."""
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        try:
            return json.loads(p.stdout)
        except json.JSONDecodeError as e:
            self.fail(f"stdout is not one JSON document ({e}); it begins with "
                      f"{p.stdout[:300]!r}")

    def test_design_json(self):
        p = lab("design", "--json")
        doc = self.one_json_document(p)
        for key in ("Ad", "Bd", "lqr_gain", "nbar", "kalman_gain", "impulse_u_to_arm",
                    "spectral_radius", "predicted_max_error"):
            self.assertIn(key, doc)
        self.assertTrue(p.stdout.lstrip().startswith("{"))

    def test_identify_json(self):
        record = os.path.join(self.run_dir, "identification.csv")
        self.assertTrue(os.path.isfile(record), record)
        doc = self.one_json_document(lab("identify", "--data", record, "--json"))
        for key in ("Ja", "k", "b", "f", "ktau", "std", "fit_percent"):
            self.assertIn(key, doc)
        # The run's record of the simulated rig: the estimate is near the true plant of
        # paper.yaml's simulator (Ja 0.0991; the README reports within 0.2 %, 1 % here).
        self.assertAlmostEqual(doc["Ja"], 0.0991, delta=0.01 * 0.0991)

    def test_bench_json(self):
        if os.environ.get("FLEXARM_BENCHMARKS") != "1":
            self.skipTest("built without FLEXARM_BUILD_BENCHMARKS")
        doc = self.one_json_document(lab("bench", "--json", "--filter", "BM_RiccatiUpdate/375$"))
        self.assertEqual([b["name"] for b in doc["benchmarks"]], ["BM_RiccatiUpdate/375"])

    def test_monitor_json_once(self):
        # No experiment on this domain: the one view says so, and is all stdout holds.
        p = lab("monitor", "--json", "--once", "--seconds", "1", "--domain", MONITOR_DOMAIN,
                timeout=120)
        doc = self.one_json_document(p)
        self.assertIsInstance(doc, dict)
        self.assertEqual(p.stdout.strip().count("\n"), 0, "--once prints one line")

    def test_export_csv(self):
        p = lab("export", "--run", self.run_dir, "--topic", "trial", "--csv", timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        rows = list(csv.reader(io.StringIO(p.stdout)))
        self.assertEqual(rows[0][:2], ["plant_id", "iteration"], f"header: {rows[0]}")
        for name in ("max_error_encoder", "max_error_estimate", "rms_error_encoder",
                     "rms_error_estimate", "ratio"):
            self.assertIn(name, rows[0])
        body = rows[1:]
        self.assertEqual([int(r[1]) for r in body], list(range(ITERATIONS + 1)))
        for r in body:
            self.assertEqual(len(r), len(rows[0]), r)
            for v in r:
                float(v)  # every cell a number (NULL is written NaN)

    def test_export_out_file_leaves_stdout_empty(self):
        out = os.path.join(self.tmp, "trial.csv")
        p = lab("export", "--run", self.run_dir, "--topic", "trial", "--csv", "--out", out,
                timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        self.assertEqual(p.stdout, "")
        with open(out) as f:
            self.assertEqual(f.readline().split(",")[:2], ["plant_id", "iteration"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
