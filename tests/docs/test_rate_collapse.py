#!/usr/bin/python3
"""bench/paper/rate_collapse.py: the χ² tail against known values, and the collapse test on
counts drawn from one curve (not rejected, at the rate a 5 % test allows) and from two
(rejected)."""
import pathlib
import sys
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "bench" / "paper"))
import rate_collapse  # noqa: E402


def synthetic(rng, a, b, mean_ar, exposure=40.0, parents=3):
    """counts() rows of one run whose scaled rate is exp(a_k + b meanAR)."""
    rows = []
    for j in range(parents):
        for m in mean_ar:
            rows.append((j, m, rng.poisson(exposure * np.exp(a[j] + b * m)), exposure, rng.uniform(-3, 0)))
    return np.array(rows, dtype=float)


class Collapse(unittest.TestCase):
    def test_chi2_tail(self):
        # scipy.stats.chi2.sf(x, df) for these (x, df), computed once with SciPy 1.10 (even and odd df).
        for x, df, want in ((6.89, 8, 0.5485461305743853), (28.87, 8, 0.0003341917077404774), (9.4877, 4, 0.050000599541234675),
                            (2.0, 2, np.exp(-1.0)), (5.0, 5, 0.4158801869955079), (12.3, 3, 0.006423057576577938),
                            (1.0, 1, 0.31731050786291115), (40.0, 25, 0.02916439562315211)):
            self.assertAlmostEqual(rate_collapse.chi2_sf(x, df), want, delta=1e-12)

    def test_one_curve_is_rarely_rejected_and_two_are(self):
        rng = np.random.default_rng(3)
        a, m = [-1.0, -0.5, 0.0], np.linspace(7, 12, 20)
        rejected = 0
        for _ in range(200):
            runs = [synthetic(rng, a, 0.4, m[r::3]) for r in range(3)]
            rejected += rate_collapse.collapse(runs)["p"] < 0.05
        self.assertLess(rejected, 25)  # 5 % of 200 is 10; binomial sd about 3
        self.assertGreater(rejected, 1)
        apart = [synthetic(rng, a, 0.4, m), synthetic(rng, a, 0.7, m), synthetic(rng, a, 0.4, m)]
        result = rate_collapse.collapse(apart)
        self.assertLess(result["p"], 1e-3)
        self.assertAlmostEqual(result["slopes"][1], 0.7, delta=0.1)


if __name__ == "__main__":
    unittest.main()
