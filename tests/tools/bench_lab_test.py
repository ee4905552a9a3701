"""tools/lab bench-lab (tools/bench_lab/bench_lab.py) on this build: one rig, one learning
trial, with simple discovery and with the discovery server (DDS domain from
FLEXARM_TEST_DOMAIN, 127.0.0.1 only); the JSON keys docs/many-rigs.md names, each with a value
that could only come from a real run. Also its percentile, its refusal of a bad --plants, and
flexarm-run's refusal of runs whose participants exceed what simple discovery reaches."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

SOURCE = os.environ["FLEXARM_SOURCE_DIR"]
BUILD = os.environ["FLEXARM_BUILD_DIR"]
DOMAIN = os.environ["FLEXARM_TEST_DOMAIN"]
sys.path.insert(0, os.path.join(SOURCE, "tools", "bench_lab"))
import bench_lab  # noqa: E402

KEYS = ("plants", "wall_s", "discovery_s", "learner_p99_ms", "recorder_lag_ms", "rss_mb_total",
        "participants")


class BenchLab(unittest.TestCase):
    def test_nearest_rank_percentile(self):
        # As services/node/percentile.hpp: rank ceil(p n / 100), 1-based.
        values = list(range(1, 101))
        self.assertEqual(bench_lab.nearest_rank(values, 50), 50)
        self.assertEqual(bench_lab.nearest_rank(values, 99), 99)
        self.assertEqual(bench_lab.nearest_rank([7.0], 99), 7.0)
        self.assertEqual(bench_lab.nearest_rank([3, 1, 2], 50), 2)
        self.assertIsNone(bench_lab.nearest_rank([], 50))

    def test_a_bad_plant_list_is_refused_naming_it(self):
        r = subprocess.run([sys.executable, os.path.join(SOURCE, "tools", "bench_lab",
                                                         "bench_lab.py"),
                            "--bin-dir", os.path.join(BUILD, "bin"), "--root", SOURCE,
                            "--plants", "1,two"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("'1,two'", r.stderr)

    def refused(self, *extra):
        with tempfile.TemporaryDirectory() as out:
            return subprocess.run([os.path.join(BUILD, "bin", "flexarm-run"), "--bin-dir",
                                   os.path.join(BUILD, "bin"), "--root", SOURCE,
                                   "--skip-identify", "--domain", DOMAIN, "--out", out, *extra],
                                  capture_output=True, text=True, timeout=60)

    def test_runs_beyond_the_participant_ids_of_simple_discovery_need_the_server(self):
        # --skip-identify. Shared estimator, controller and supervisor (the default): N plants
        # + 3 + learner and recorder, 28 rigs are 33; one process per role and rig: 4 N + 2,
        # 8 rigs are 34; every role shared: N + 6 is fine (without identification).
        for extra, shared, participants in (
                (("--plants", "28"), bench_lab.SHAREABLE[1:], 33),
                (("--plants", "8", "--shared-roles", "none"), (), 34)):
            r = self.refused(*extra)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn(f"--plants {extra[1]}", r.stderr)
            self.assertIn(f"{participants} participants", r.stderr)
            self.assertIn("flexarm_discovery_client", r.stderr)
            self.assertEqual(bench_lab.participants_of(int(extra[1]), list(shared)), participants)
        self.assertEqual(bench_lab.participants_of(32, list(bench_lab.SHAREABLE)), 6)
        # Identifying: an identifier per rig beside the plants while it runs.
        self.assertEqual(bench_lab.participants_of(32, list(bench_lab.SHAREABLE), True), 34)
        self.assertEqual(bench_lab.participants_of(4, (), True), 18)

    def test_an_unknown_shared_role_is_refused_naming_it(self):
        r = self.refused("--plants", "2", "--shared-roles", "controller,learner")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("'learner' is not one of plant, estimator, controller, supervisor", r.stderr)

    def test_one_rig_with_both_discoveries(self):
        with tempfile.TemporaryDirectory() as out:
            r = subprocess.run([sys.executable, os.path.join(SOURCE, "tools", "bench_lab",
                                                             "bench_lab.py"),
                                "--bin-dir", os.path.join(BUILD, "bin"), "--root", SOURCE,
                                "--plants", "1", "--iterations", "1", "--discovery", "both",
                                "--domain", DOMAIN, "--out", out, "--json"],
                               capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            doc = json.loads(r.stdout)
            self.assertEqual(doc["iterations"], 1)
            runs = doc["runs"]
            self.assertEqual([x["discovery"] for x in runs], ["simple", "server"])
            for run in runs:
                with self.subTest(discovery=run["discovery"]):
                    for key in KEYS:
                        self.assertIn(key, run)
                        self.assertIsNotNone(run[key], key)
                    self.assertTrue(run["completed"])
                    self.assertEqual(run["plants"], 1)
                    # plant, controller, estimator, supervisor, learner, recorder
                    self.assertEqual(run["participants"], 6)
                    self.assertGreater(run["discovery_s"], 0.0)
                    self.assertLess(run["discovery_s"], run["wall_s"])
                    # U(1) after trial 0, U(2) after trial 1.
                    self.assertEqual(run["learner_updates"], 2)
                    self.assertGreater(run["learner_p99_ms"], 0.0)
                    self.assertGreater(run["recorder_lag_ms"], 0.0)
                    self.assertLessEqual(run["recorder_lag_p50_ms"], run["recorder_lag_ms"])
                    # Six Fast DDS processes: each above 5 MiB.
                    self.assertGreater(run["rss_mb_total"], 6 * 5.0)
                    self.assertEqual(sorted(run["cpu_s"]), ["controller", "estimator", "learner",
                                                            "plant", "recorder", "supervisor"])
                    self.assertGreater(run["recorder_rows_per_s"], 0.0)
                    # The recorder takes the live samples over UDP (--udp-only): a trial's 1127
                    # sensor, command and estimate samples, each a datagram of 50 bytes or more.
                    self.assertGreaterEqual(run["udp_datagrams"], 2 * 1127)
                    self.assertGreater(run["udp_bytes_per_trial"], 1127 * 50)
                    self.assertEqual(run["udp_bytes_per_trial"], round(run["udp_bytes"] / 2))
                    self.assertGreaterEqual(run["udp_dropped"], 0)
            # Two trials of 376 sensor, 375 command, 376 estimate and 375 applied rows each.
            wall = runs[0]["wall_s"]
            self.assertAlmostEqual(runs[0]["recorder_rows_per_s"] * wall, 2 * 1502, delta=2)


if __name__ == "__main__":
    unittest.main(verbosity=2)
