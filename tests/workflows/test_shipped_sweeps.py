"""The shipped sweep configs (data/workflows/*.yaml) as a user would run them: every variant of
every sweep, its seed settings applied as the Snakefile applies them, is a scene needle-dem
accepts (`needle-dem validate`: insertion and meshes built), and no two configs write into the
same folder, so that no run can replace another's files. Usage: test_shipped_sweeps.py --build BUILD"""
import glob
import json
import os
import sys
import tempfile
import unittest

import support

try:
    import yaml
except ImportError:
    print("skipped: no PyYAML (Debian package python3-yaml)")
    sys.exit(support.SKIP)
from needlereport.variant import make_variant  # noqa: E402

BUILD = os.path.abspath(support.take_option("--build", os.path.join(support.ROOT, "build")))
CONFIGS = sorted(glob.glob(os.path.join(support.ROOT, "data", "workflows", "*.yaml")))


def load(path):
    with open(path) as f:
        return yaml.safe_load(f)


class ShippedSweeps(unittest.TestCase):
    def test_every_variant_is_a_scene_needle_dem_accepts(self):
        sweeps = [c for c in CONFIGS if "variants" in load(c)]
        self.assertGreaterEqual(len(sweeps), 10)
        with tempfile.TemporaryDirectory(prefix="needle-sweeps-") as tmp:
            for config in sweeps:
                c = load(config)
                base = os.path.join(support.ROOT, c["base_scene"])
                for name, v in c["variants"].items():
                    # As workflows/Snakefile's overrides(): the config's set_all, then the variant's own set.
                    sets = {**(c.get("set_all") or {}), **(v.get("set") or {})}
                    out = os.path.join(tmp, os.path.basename(config), name, "scene.json")
                    os.makedirs(os.path.dirname(out))
                    scene = make_variant(base, list(sets.items()), out)
                    with open(out, "w") as f:
                        json.dump(scene, f)
                    r = support.run([os.path.join(BUILD, "dem", "needle-dem"), "validate", out], timeout=60)
                    self.assertEqual(r.returncode, 0, f"{os.path.basename(config)} variant {name}: {r.stderr[-2000:]}")

    def test_no_two_configs_write_into_one_folder(self):
        outs = {}
        for config in CONFIGS:
            out = load(config).get("out")
            if out is not None:
                outs.setdefault(os.path.normpath(out), []).append(os.path.basename(config))
        self.assertGreaterEqual(len(outs), 10)
        shared = {o: names for o, names in outs.items() if len(names) > 1}
        self.assertEqual(shared, {})


if __name__ == "__main__":
    unittest.main()
