"""tools/lab shm-clean: the data-sharing segments that no process maps and that are more than
a minute old are removed; one a process maps, and one just made, stay."""

import mmap
import os
import re
import subprocess
import time
import unittest

SOURCE = os.environ["FLEXARM_SOURCE_DIR"]
BUILD = os.environ["FLEXARM_BUILD_DIR"]


class ShmClean(unittest.TestCase):
    def setUp(self):
        tag = f"flexarmtest.{os.getpid()}"
        self.paths = {k: f"/dev/shm/fast_datasharing_{tag}.{k}" for k in ("old", "mapped", "new")}
        for path in self.paths.values():
            with open(path, "wb") as f:
                f.write(b"\0" * 4096)
        two_minutes_ago = time.time() - 120
        for k in ("old", "mapped"):
            os.utime(self.paths[k], (two_minutes_ago, two_minutes_ago))
        self.file = open(self.paths["mapped"], "r+b")
        self.map = mmap.mmap(self.file.fileno(), 4096)  # as a live writer (or reader) maps it

    def tearDown(self):
        self.map.close()
        self.file.close()
        for path in self.paths.values():
            if os.path.exists(path):
                os.remove(path)

    def test_only_what_no_process_maps_and_is_old_is_removed(self):
        env = dict(os.environ, FLEXARM_BUILD_DIR=BUILD)
        r = subprocess.run([os.path.join(SOURCE, "tools", "lab"), "shm-clean"], env=env,
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout, "")  # everything tools/lab says goes to stderr
        self.assertFalse(os.path.exists(self.paths["old"]), r.stderr)
        self.assertTrue(os.path.exists(self.paths["mapped"]), r.stderr)
        self.assertTrue(os.path.exists(self.paths["new"]), r.stderr)
        m = re.search(r"\[lab\] shm: (\d+) unused data-sharing segments removed", r.stderr)
        self.assertIsNotNone(m, r.stderr)
        self.assertGreaterEqual(int(m.group(1)), 1)


if __name__ == "__main__":
    unittest.main(verbosity=2)
