"""bench/paper/paper_comparison.py on copies of bench/results: the page is written, every row of its
table has a verdict, and a missing or broken results file gives "not yet reproduced", not a crash.

Each case copies bench/results into a temporary folder, changes the copy (a file removed, a
paper-kernels file added or broken), runs the generator on it and reads the page it wrote.

Standard library only; run from anywhere: python3 tests/docs/test_paper_comparison.py
"""
import json
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "bench" / "paper" / "paper_comparison.py"
RESULTS = ROOT / "bench" / "results"
VERDICTS = {"agrees", "partly", "disagrees", "not yet reproduced"}
HEADER = ["where", "claim", "paper", "ours", "verdict", "explanation", "source"]

EXAMPLE = {  # the layout bench/paper/kernel_study.py writes, with made-up numbers
    "likelihood": {"A": 2.0, "p": -0.4, "c": 0.0, "A_se": 0.8, "p_se": 0.04, "c_se": 0.03, "events": 400},
    "paper_method": {r: {"A": 0.05, "p": p, "c": 0.1, "A_se": 0.01, "p_se": 0.05, "c_se": 0.05}
                     for r, p in (("interval", -0.4), ("net", -0.3), ("cumulative", 0.55))},
    "anatomy": {"groups": {"all": {"slope_in_W": -0.4}}, "burst": {"fraction_of_events_in_first_1pc_of_W": 0.1}},
}


def table(page):
    """The rows of the page's claims table as dicts keyed by HEADER."""
    lines = [l for l in page.splitlines() if l.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    assert head == HEADER, head
    return [dict(zip(HEADER, (c.strip() for c in l.strip("|").split(" | ")))) for l in lines[1:]]


class PaperComparison(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="paper-comparison-"))
        self.results = self.tmp / "results"
        shutil.copytree(RESULTS, self.results)

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def run_generator(self):
        out = self.tmp / "docs" / "paper-comparison.md"
        p = subprocess.run([sys.executable, str(SCRIPT), "--results", str(self.results), "--out", str(out)],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertTrue(out.is_file())
        return out.read_text(encoding="utf-8")

    def rows_of(self, page, where, claim_start):
        return [r for r in table(page) if r["where"] == where and r["claim"].startswith(claim_start)]

    def test_page_and_verdicts(self):
        page = self.run_generator()
        self.assertTrue(page.startswith("# "))
        self.assertIn("bench/paper/paper_comparison.py --results bench/results --out docs/paper-comparison.md", page)
        rows = table(page)
        self.assertGreaterEqual(len(rows), 40)
        for r in rows:
            self.assertIn(r["verdict"], VERDICTS, r)
            if r["verdict"] == "not yet reproduced":
                self.assertIn("needs", r["explanation"], r)
            else:
                self.assertTrue(r["source"].startswith("["), r)
        figures = {r["where"].split(",")[0] for r in rows}
        for f in ["Fig. 3", "Table 1", "Table 4", "Table 5"] + [f"Fig. {n}" for n in (6, 7, 10, 12, 13, 15, 16, 17, 20)]:
            self.assertIn(f, figures)

    def test_missing_file_is_not_yet_reproduced(self):
        (self.results / "dem-chalk-compression.md").unlink()
        (self.results / "paper-fig21b.md").unlink()
        page = self.run_generator()
        for where, claim in (("Fig. 6", "lid load"), ("Fig. 7", "mode"), ("Fig. 21b", "log-normal a")):
            rows = self.rows_of(page, where, claim)
            self.assertEqual(len(rows), 1, (where, claim))
            self.assertEqual(rows[0]["verdict"], "not yet reproduced")

    def test_kernel_files_one_row_each(self):
        (self.results / "paper-kernels-example.json").write_text(json.dumps(EXAMPLE))
        (self.results / "paper-kernels-broken.json").write_text("{")
        page = self.run_generator()
        rows = self.rows_of(page, "Fig. 18b", "p, by the paper's method")
        by = {r["claim"].rsplit("`", 2)[1]: r for r in rows}
        self.assertEqual(by["example"]["verdict"], "agrees")
        self.assertEqual(by["broken"]["verdict"], "not yet reproduced")
        p_rows = {r["claim"].rsplit("`", 2)[1]: r for r in self.rows_of(page, "Fig. 18b", "p, by the likelihood")}
        self.assertEqual(p_rows["example"]["verdict"], "disagrees")

    def test_daughter_law_chi2_adds_over_seeds(self):
        """Fig. 20's self-similarity: one seed's χ² 12 on 4 dof is past 4 + 2 sqrt(8) = 9.7; with a
        second seed's 2 on 4 the sum, 14 on 8, is within 8 + 2 sqrt(16) = 16."""
        def run(chi2):
            return {"daughters_by_parent": {"chi2": chi2, "dof": 4, "classes": [{"parent_ar": 6, "sd": 0.1}]}}
        for name, runs in (("one", [run(12.0)]), ("two", [run(12.0), run(2.0)])):
            (self.results / f"paper-kernels-{name}.json").write_text(json.dumps({**EXAMPLE, "runs": runs}))
        rows = self.rows_of(self.run_generator(), "Fig. 20", "daughter law the same")
        by = {r["claim"].rsplit("`", 2)[1]: r for r in rows}
        self.assertEqual(by["one"]["verdict"], "disagrees")
        self.assertEqual(by["two"]["verdict"], "agrees")
        self.assertIn("summed 14.0 on 8 dof", by["two"]["ours"])

    def test_in_sample_reads_the_seeds_mean(self):
        """Fig. 21a over seeds: the verdict reads the mean of each seed's largest total variation."""
        def run(tv):
            return {"report": "r.json", "rows": 10, "max_total_variation": tv, "max_wasserstein1": 0.1,
                    "max_mean_ar_difference": 0.1}
        for name, tvs in (("near", [0.045, 0.054]), ("far", [0.046, 0.060])):
            runs = [run(tv) for tv in tvs]
            (self.results / f"paper-kernels-{name}.json").write_text(
                json.dumps({**EXAMPLE, "in_sample": {"per_run": runs}}))
        rows = self.rows_of(self.run_generator(), "Fig. 21a", "in-sample PBM")
        by = {r["claim"].rsplit("`", 2)[1]: r for r in rows}
        self.assertEqual(by["near"]["verdict"], "agrees")
        self.assertEqual(by["far"]["verdict"], "disagrees")
        self.assertIn("0.046, 0.060 (mean 0.053)", by["far"]["ours"])

    def test_fig9_slabs_judged_in_every_seed(self):
        """Fig. 9c's upper slab against the lower after the first revolution: each seed's excess
        must pass its Poisson noise (z > 2). Seeds with z 8.5 and 0.6 are "disagrees", not an average."""
        one = json.loads((RESULTS / "paper-fig9-full.json").read_text())

        def seed(up_later, low_later):
            per = dict(one["breaks_per_revolution"])
            per["slabs"] = [[267] + [up_later // 9] * 9, [410] + [low_later // 9] * 9]
            return {"run": "r", "command": "c", "breaks_per_revolution": per, "maps": one["maps"]}
        for seeds, verdict in (([seed(387, 180), seed(405, 198)], "partly"), ([seed(387, 180), seed(198, 180)], "disagrees")):
            (self.results / "paper-fig9-full.json").write_text(json.dumps({**one, "seeds": seeds}))
            row = self.rows_of(self.run_generator(), "Fig. 9c", "more breaks at 20D")[0]
            self.assertEqual(row["verdict"], verdict, row["ours"])
            self.assertIn("2 seeds", row["ours"])

    def test_chalk_plane_sampling_explains_the_falling_load(self):
        """Fig. 5a's spacing row says why the mean load falls with finer planes when
        dem-chalk-plane-sampling.json is there: the seed-paired R/2 less 2D load (-350 ± 50 from
        these made-up seeds), the readings, and the gap each raised-strength run closes: all of it
        where what is left is within twice its standard error (D: +10 ± 10), else the share (2D:
        -200 ± 0, 43 %); with 2.1D planes (a plane at mid-length), how much less than 2D they carry.
        Without the file the row says nothing of it."""
        made_up = {"load_70mm": {"R/2": [600.0, 700.0], "2D": [1000.0, 1000.0], "D": [700.0, 700.0], "R": [650.0, 650.0],
                                 "R/2 raised to 2D": [800.0, 800.0], "R/2 raised to D": [700.0, 720.0],
                                 "R/2 raised to R": [640.0, 660.0], "2.1D": [800.0, 780.0], "R/2 raised to 2.1D": [790.0, 790.0]},
                   "readings": {"2D": {"mean": [0.79, 0.81]}, "R/2": {"mean": [0.96, 0.98]}, "2.1D": {"mean": [0.78, 0.80]}}}
        path = self.results / "dem-chalk-plane-sampling.json"
        path.write_text(json.dumps(made_up))
        row = self.rows_of(self.run_generator(), "Fig. 5a", "breakable loads insensitive")[0]
        self.assertIn("R/2 less 2D at 70 mm: -350 ± 50 N", row["explanation"])
        self.assertIn("2D planes read 0.8 of its largest stress, R/2 planes 0.97", row["explanation"])
        self.assertIn("give 43 % of 2D's extra load, all of D's and all of R's", row["explanation"])
        self.assertIn("2.1D planes read 0.79 of it and carry 210 ± 10 N less than 2D, and the raised strength gives "
                      "all of 2.1D's", row["explanation"])
        path.unlink()
        row = self.rows_of(self.run_generator(), "Fig. 5a", "breakable loads insensitive")[0]
        self.assertNotIn("planes read", row["explanation"])

    def test_empty_results(self):
        shutil.rmtree(self.results)
        self.results.mkdir()
        rows = table(self.run_generator())
        measured = [r for r in rows if r["verdict"] != "not yet reproduced"]
        self.assertTrue(all(r["where"].startswith(("Fig. 3", "Table")) for r in measured), measured)


if __name__ == "__main__":
    unittest.main()
