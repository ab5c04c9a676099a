#!/usr/bin/python3
"""bench/paper/fig11b_12.py and fig12_scaled_cell.py on hand-made runs. Fig. 11b's permutation
test of the sizes' stress distributions: the count of relabellings (the multinomial coefficient),
p-values under "the size does not matter" (rejected at about the rate a 5 % test allows), and
sizes whose distributions differ (all three: the smallest p the test can give; one: under 0.05,
as small as nine runs allow). The floor-gap test's verdict (a size gap removed, halved, kept; one
seed). The whole-cell test's verdict on the sd step (gone, kept, too spread to tell; one seed),
its Fig. 12 yardstick, the groups' effects, and the two groups of Table 3 it computes."""
import json
import math
import pathlib
import sys
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bench" / "paper"))
import fig11b_12  # noqa: E402
import fig12_scaled_cell  # noqa: E402

EDGES = np.linspace(0.0, 1.0, 21)


def run(rng, probabilities, samples=400):
    """A run as fig11b_12.read gives it: one stress record per revolution 0-3."""
    counts = np.array([rng.multinomial(samples, probabilities) for _ in range(4)])
    return {"stress_work": np.arange(4.0), "per_rev": 1.0, "counts": counts, "edges": EDGES}


def runs_by_seed(rng, tails=None):
    """Three seeds of the three sizes; tails: per size the decay of its distribution over the
    bins (all alike without)."""
    out = []
    for _ in range(3):
        seed = {}
        for n in fig11b_12.SIZES:
            p = np.exp(-np.linspace(0, (tails or {}).get(n, 4.0), 20))
            seed[n] = run(rng, p / p.sum())
        out.append(seed)
    return out


class SizePermutation(unittest.TestCase):
    def test_every_relabelling_once(self):
        labels = tuple("aaabbbccc")
        self.assertEqual(len(set(fig11b_12.labelings(labels))), math.factorial(9) // math.factorial(3) ** 3)

    def test_same_distribution_is_rarely_rejected(self):
        rng = np.random.default_rng(5)
        rejected = sum(fig11b_12.stress_test(runs_by_seed(rng))[0]["p"] < 0.05 for _ in range(20))
        self.assertLess(rejected, 5)  # 5 % of 20 is 1; binomial sd about 1

    def test_sizes_that_differ_are_found(self):
        # Three different sizes: the observed grouping is the most extreme, p = 3!/1680.
        rng = np.random.default_rng(7)
        test = fig11b_12.stress_test(runs_by_seed(rng, {"d20": 4.0, "d25": 2.5, "d30": 1.0}))
        for rev in range(4):
            self.assertLess(test[rev]["p"], 0.01)
            self.assertGreater(test[rev]["between_sizes"], test[rev]["between_seeds"])
        # One size apart: the 60 of 1,680 groupings that keep its three runs together are about as
        # extreme as the observed one, so p is seldom far below 0.036; it stays under 0.05.
        test = fig11b_12.stress_test(runs_by_seed(rng, {"d30": 2.0}))
        for rev in range(4):
            self.assertLess(test[rev]["p"], 0.05)


def family(d20, d30, floor=0.05, mean_ar=(8.0, 8.0)):
    """A family as fig11b_12.family gives it, only what gap_summary reads: per seed the breaks per
    original of D 2 and 3 mm, and their final mean AR."""
    causes = {n: [{"breaks_per_particle": b, "breaks_on_floor_per_particle": floor, "blade_gap_over_D": 0.5} for b in bs]
              for n, bs in (("d20", d20), ("d30", d30))}
    return {"causes": causes, "seeds": len(d20), "seed_sd_final_mean": 0.1,
            "final_mean_ar_seeds": {"d20": [mean_ar[0]] * len(d20), "d30": [mean_ar[1]] * len(d20)}}


class FloorGapVerdict(unittest.TestCase):
    FIXED = family([0.28, 0.27, 0.29], [0.40, 0.41, 0.39])  # D 3 mm breaks 0.12 more, seed sd 0.01

    def test_a_size_gap_scaling_removes_is_the_cause(self):
        s = fig11b_12.gap_summary(self.FIXED, family([0.28, 0.27, 0.29], [0.28, 0.29, 0.27]))
        self.assertEqual(s["verdict"], "the cause")
        self.assertAlmostEqual(s["removed"], 1.0)

    def test_a_size_gap_that_shrinks_past_the_seeds_is_part_of_the_cause(self):
        s = fig11b_12.gap_summary(self.FIXED, family([0.28, 0.27, 0.29], [0.34, 0.35, 0.33]))
        self.assertEqual(s["verdict"], "part of the cause")
        self.assertAlmostEqual(s["removed"], 0.5)

    def test_a_size_gap_that_stays_within_the_seeds_is_not_the_cause(self):
        s = fig11b_12.gap_summary(self.FIXED, family([0.28, 0.27, 0.29], [0.395, 0.405, 0.385]))
        self.assertEqual(s["verdict"], "not the cause")

    def test_one_seed_is_not_judged(self):
        s = fig11b_12.gap_summary(family([0.28], [0.40]), family([0.28], [0.28]))
        self.assertEqual(s["verdict"], "not judged (one seed)")


def settings(d20, gap, similar, cell=None):
    """The settings as fig12_scaled_cell reads them: per seed the final sd of AR (given), mean AR
    and breaks per original (the same everywhere unless `cell` gives the scaled cell's mean AR)."""
    one = lambda sds, m=7.8: {"sd_ar": sds, "mean_ar": [m] * len(sds) if isinstance(m, float) else m,  # noqa: E731
                              "causes": [{"breaks_per_particle": 0.3}] * len(sds)}
    out = {"d20": one(d20), "d30_gap": one(gap), "d30_similar": one(similar)}
    if cell is not None:
        out["d30_cell"] = one(similar, cell)
    return out


class ScaledCellVerdict(unittest.TestCase):
    D20, GAP = [2.61, 2.62, 2.63], [2.65, 2.66, 2.67]  # D 3 mm's sd 0.04 above D 2 mm's, seed sd 0.01

    def test_a_step_that_vanishes_when_the_cell_scales_is_the_cause(self):
        s = fig12_scaled_cell.sd_step_cause(settings(self.D20, self.GAP, [2.61, 2.62, 2.63]), "d30_similar")
        self.assertEqual(s["verdict"], "the cause")
        self.assertAlmostEqual(s["change"][0], -0.04)

    def test_a_step_that_stays_is_not_the_cause(self):
        s = fig12_scaled_cell.sd_step_cause(settings(self.D20, self.GAP, [2.655, 2.665, 2.675]), "d30_similar")
        self.assertEqual(s["verdict"], "not the cause")
        self.assertAlmostEqual(s["scaled"]["sd_ar"][0], 0.045)

    def test_seeds_too_spread_to_tell_decide_nothing(self):
        s = fig12_scaled_cell.sd_step_cause(settings(self.D20, self.GAP, [2.57, 2.64, 2.71]), "d30_similar")
        self.assertEqual(s["verdict"], "not decided by these seeds")

    def test_one_seed_is_not_judged(self):
        s = fig12_scaled_cell.sd_step_cause(settings([2.62], [2.66], [2.62]), "d30_similar")
        self.assertEqual(s["verdict"], "not judged (one seed)")

    def test_fig12_judges_the_sd_step_against_the_pooled_seeds(self):
        f = fig12_scaled_cell.fig12(settings(self.D20, self.GAP, [2.61, 2.62, 2.63]), "d30_similar")
        self.assertEqual(f["verdict"], "agrees")
        f = fig12_scaled_cell.fig12(settings(self.D20, self.GAP, [2.66, 2.67, 2.68]), "d30_similar")
        self.assertAlmostEqual(f["tolerance_sd"], 2 * math.sqrt(2 / 3) * 0.01)
        self.assertEqual(f["verdict"], "disagrees")

    def test_a_group_matters_only_past_the_seeds(self):
        same = fig12_scaled_cell.group_effects(settings(self.D20, self.GAP, self.D20, [7.79, 7.80, 7.81]))
        self.assertEqual(list(same), ["both"])  # only the similar and the scaled cell given
        self.assertFalse(same["both"]["differs"])
        lower = fig12_scaled_cell.group_effects(settings(self.D20, self.GAP, self.D20, [7.0, 7.05, 6.95]))
        self.assertTrue(lower["both"]["differs"])
        self.assertAlmostEqual(lower["both"]["mean_ar"][0], -0.8)


class WholeCellGroups(unittest.TestCase):
    """The groups of Table 3 a whole-cell scaling may change, on the shipped reference scene: the
    Froude number ω²D_c/g and σ_lid D_c²/(M_p g), by hand, and their scaling laws."""

    def scene(self, scale=1.0, g=9.81, rpm=45.0):
        s = json.loads(fig12_scaled_cell.REFERENCE_SCENE.read_text())
        s["walls"][1]["radius"] *= scale
        s["particles"][0]["radius"] *= scale
        s["gravity"] = [0, 0, -g]
        s["phases"][2]["walls"]["impeller"]["rotate"]["rpm"] = rpm
        return s

    def test_by_hand_on_the_full_size_cell(self):
        g = fig12_scaled_cell.groups(self.scene())
        self.assertAlmostEqual(g["froude"], (45 * 2 * math.pi / 60) ** 2 * 0.2 / 9.81)
        needle = math.pi * 1e-6 * 0.018 + 4 / 3 * math.pi * 1e-9  # m³: a 2 mm cylinder 18 mm long and two hemispheres
        self.assertAlmostEqual(g["lid_over_weight"], 219.0 * 0.04 / (16200 * 1384.3 * needle * 9.81))

    def test_complete_similarity_keeps_both(self):
        a, b = fig12_scaled_cell.groups(self.scene()), fig12_scaled_cell.groups(self.scene(1.5, 9.81 / 1.5, 30.0))
        self.assertAlmostEqual(b["froude"] / a["froude"], 1.0)
        self.assertAlmostEqual(b["lid_over_weight"] / a["lid_over_weight"], 1.0)

    def test_the_cell_alone_moves_both_by_its_scale(self):
        a, b = fig12_scaled_cell.groups(self.scene()), fig12_scaled_cell.groups(self.scene(1.5))
        self.assertAlmostEqual(b["froude"] / a["froude"], 1.5)
        self.assertAlmostEqual(b["lid_over_weight"] / a["lid_over_weight"], 1 / 1.5)


if __name__ == "__main__":
    unittest.main()
