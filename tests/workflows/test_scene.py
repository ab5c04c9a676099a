"""Scene handling of the workflows: the breakage phase's omega and sigma_lid/sigma_Y as needle-dem's
work clock reads them, the W(t) cross-check, and scene variants (workflows/scene-variant)."""
import json
import math
import os
import tempfile
import unittest

import numpy as np

import support
from needlereport.demfile import DemRun, check_work_clock
from needlereport.errors import InputError
from needlereport.scene import breakage_conditions


def scene(phases, materials=None):
    return {"materials": materials or [{"name": "n", "tensile_strength": 5e5}, {"name": "wall"}],
            "walls": [{"name": "imp", "role": "impeller"}, {"name": "top", "role": "lid"}], "phases": phases}


SERVO = {"top": {"servo": {"stress": 219.0, "area": 0.01}}}


class Conditions(unittest.TestCase):
    def test_settings_of_earlier_phases_carry_into_the_breakage_phase(self):
        c = breakage_conditions(scene([{"walls": SERVO}, {"walls": {"imp": {"rotate": {"rpm": 45}}}}, {"breakage": True}]), "s.json")
        self.assertEqual(c.phase_index, 2)
        self.assertAlmostEqual(c.omega_rad_s, 45 * 2 * math.pi / 60, places=14)
        self.assertEqual(c.sigma_ratio, 219.0 / 5e5)

    def test_rad_s_and_the_largest_strength(self):
        mats = [{"name": "a", "tensile_strength": 1e5}, {"name": "b", "tensile_strength": 4e5}]
        c = breakage_conditions(scene([{"walls": {**SERVO, "imp": {"rotate": {"rad_s": -3.0}}}, "breakage": True}], mats), "s.json")
        self.assertEqual((c.omega_rad_s, c.sigma_y), (3.0, 4e5))

    def test_a_stopped_impeller_gives_no_work(self):
        s = scene([{"walls": {**SERVO, "imp": {"rotate": {"rpm": 45}}}}, {"walls": {"imp": {"stop": True}}, "breakage": True}])
        with self.assertRaises(InputError) as e:
            breakage_conditions(s, "s.json")
        self.assertIn("/phases/1", str(e.exception))

    def test_a_scene_without_breakage_is_refused(self):
        with self.assertRaises(InputError) as e:
            breakage_conditions(scene([{"walls": SERVO}]), "s.json")
        self.assertIn("without breakage", str(e.exception))

    def test_work_clock_mismatch_is_refused_with_the_numbers(self):
        c = breakage_conditions(scene([{"walls": {**SERVO, "imp": {"rotate": {"rad_s": 2.0}}}, "breakage": True}]), "s.json")
        t = np.array([0.0, 1.0, 2.0, 3.0])
        run = DemRun(path="dem.h5", time=t, work=np.zeros(4), edges=np.array([0.5, 1.5]), counts=np.ones((4, 1)),
                     mean_ar=np.ones(4), sd_ar=np.zeros(4), t_break=1.0, start_row=1, scene={}, conditions=c)
        run.work = c.work_rate * np.clip(t - 1.0, 0, None)
        check_work_clock(run)  # consistent
        run.work = run.work * 1.01
        with self.assertRaises(InputError) as e:
            check_work_clock(run)
        self.assertIn("/histograms/work", str(e.exception))


class Variants(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.out = os.path.join(self.dir.name, "v", "scene.json")

    def tearDown(self):
        self.dir.cleanup()

    def variant(self, *sets):
        return support.run(support.tool("scene-variant") + [support.TINY_SCENE, "-o", self.out] + [f"--set={s}" for s in sets])

    def test_values_are_set_and_the_mesh_still_found(self):
        r = self.variant("/phases/2/walls/impeller/rotate/rpm=30", "/particles/0/aspect_ratio=8.5")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.out) as f:
            v = json.load(f)
        self.assertEqual(v["phases"][2]["walls"]["impeller"]["rotate"]["rpm"], 30)
        self.assertEqual(v["particles"][0]["aspect_ratio"], 8.5)
        stl = next(w["stl"] for w in v["walls"] if "stl" in w)
        self.assertTrue(os.path.exists(os.path.join(os.path.dirname(self.out), stl)), stl)

    def test_a_path_the_base_scene_lacks_is_refused_by_its_json_path(self):
        for pointer, says in [("/phases/2/walls/impeller/rotate/rmp", "no key 'rmp' at /phases/2/walls/impeller/rotate"),
                              ("/phases/9/name", "no element 9 at /phases"),
                              ("/particle/0/count", "no key 'particle' at (the top level)")]:
            r = self.variant(f"{pointer}=1")
            self.assertEqual(r.returncode, 2, pointer)
            self.assertIn(pointer, r.stderr)
            self.assertIn(says, r.stderr)
            self.assertIn("tiny-scene.json", r.stderr)
            self.assertFalse(os.path.exists(self.out))

    def test_a_number_replaced_by_a_string_is_refused(self):
        r = self.variant('/materials/0/young="5.0e6"')
        self.assertEqual(r.returncode, 2)
        self.assertIn("/materials/0/young", r.stderr)

    def test_a_number_may_become_a_distribution(self):
        r = self.variant('/particles/0/aspect_ratio={"form": "gaussian", "mean": 12.0, "sd": 2.0}')
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.out) as f:
            self.assertEqual(json.load(f)["particles"][0]["aspect_ratio"]["form"], "gaussian")


if __name__ == "__main__":
    unittest.main()
