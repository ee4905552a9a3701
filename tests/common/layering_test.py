"""The layers of common/: a folder includes only its own layer and the layers below it.

Bottom to top: model/ (plant model, ZOH, simulation), control/ (Riccati, LQR/Kalman, LQG and
its closed loop), reference/, estimation/, identification/, ilc/, config/ (the YAML loader
and the design of an experiment from it). Every file in common/ is checked; a project include
must name a layer ("control/lqg.hpp"), a folder of common/ must be one of the layers, and
nothing in common/ includes services/, tools/ or generated DDS code.

Run by ctest (label unit) as `/usr/bin/python3 layering_test.py COMMON_DIR`.
"""

import os
import re
import sys
import tempfile
import unittest

LAYERS = ["model", "control", "reference", "estimation", "identification", "ilc", "config"]
RANK = {name: i for i, name in enumerate(LAYERS)}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
SOURCES = (".hpp", ".cpp", ".h", ".cc")


def violations(common_dir):
    """Every breach of the layering under common_dir as 'path:line: reason' strings."""
    found = []
    for entry in sorted(os.listdir(common_dir)):
        path = os.path.join(common_dir, entry)
        if os.path.isdir(path) and entry not in RANK:
            found.append(f"{entry}/: not a layer of common/ (layers: {', '.join(LAYERS)})")
    for layer in LAYERS:
        top = os.path.join(common_dir, layer)
        if not os.path.isdir(top):
            continue
        for dirpath, _, files in os.walk(top):
            for name in sorted(files):
                if not name.endswith(SOURCES):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, common_dir)
                with open(path, encoding="utf-8") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        quote, target = m.groups()
                        first = target.split("/", 1)[0] if "/" in target else ""
                        if first in RANK:
                            if RANK[first] > RANK[layer]:
                                found.append(f"{rel}:{number}: {layer}/ includes {target}, of the "
                                             f"higher layer {first}/")
                        elif quote == '"':
                            found.append(f"{rel}:{number}: includes \"{target}\", which is not "
                                         f"in a layer of common/")
    return found


class Layering(unittest.TestCase):
    def test_common_has_no_upward_include(self):
        common = os.environ["FLEXARM_COMMON_DIR"]
        self.assertTrue(os.path.isdir(os.path.join(common, "model")), common)
        found = violations(common)
        self.assertEqual(found, [], "\n" + "\n".join(found))

    def test_the_check_finds_each_kind_of_breach(self):
        with tempfile.TemporaryDirectory(prefix="flexarm_layering_") as tmp:
            files = {
                "model/a.hpp": '#include "model/b.hpp"\n#include "control/lqg.hpp"\n',
                "model/b.cpp": "#include <Eigen/Dense>\n#include <config/experiment_config.hpp>\n",
                "control/c.cpp": '#include "model/a.hpp"\n#include "dds/participant.hpp"\n',
                "config/d.hpp": '#include "ilc/x.hpp"\n#include "model/a.hpp"\n',
                "extra/e.hpp": "",
            }
            for rel, text in files.items():
                os.makedirs(os.path.join(tmp, os.path.dirname(rel)), exist_ok=True)
                with open(os.path.join(tmp, rel), "w", encoding="utf-8") as f:
                    f.write(text)
            self.assertEqual(violations(tmp), [
                "extra/: not a layer of common/ (layers: " + ", ".join(LAYERS) + ")",
                "model/a.hpp:2: model/ includes control/lqg.hpp, of the higher layer control/",
                "model/b.cpp:2: model/ includes config/experiment_config.hpp, of the higher "
                "layer config/",
                'control/c.cpp:2: includes "dds/participant.hpp", which is not in a layer of '
                "common/",
            ])


if __name__ == "__main__":
    if len(sys.argv) > 1:
        os.environ["FLEXARM_COMMON_DIR"] = sys.argv.pop(1)
    unittest.main(verbosity=2)
