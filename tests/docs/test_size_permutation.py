#!/usr/bin/python3
"""bench/paper/fig11b_12.py, Fig. 11b's permutation test of the sizes' stress distributions: the
count of relabellings (the multinomial coefficient), p-values under "the size does not matter"
(rejected at about the rate a 5 % test allows), and sizes whose distributions differ (all three:
the smallest p the test can give; one: under 0.05, as small as nine runs allow); and the
floor-gap test's verdict on hand-made families (a size gap removed, halved, kept; one seed)."""
import math
import pathlib
import sys
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bench" / "paper"))
import fig11b_12  # noqa: E402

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


if __name__ == "__main__":
    unittest.main()
