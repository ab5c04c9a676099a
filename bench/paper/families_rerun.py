#!/usr/bin/python3
"""The families sweep rerun after a code change (some seeds, some variants), against the seeds that
paper-families.json was made from: each variant's breaks and final mean and sd of AR, before and
after, the change over the sd of a difference of two runs (sqrt 2 times the families' pooled seed
sd), and the claims judged again with the rerun seed in place of the old one. If the change only
redraws the runs, those ratios are standard normal: their squares summed over the variants follow
χ² with one degree of freedom each (roughly: a run's mean and sd of AR are not independent). It
says whether a change moves the families beyond their seed spread without rerunning every seed.

  /usr/bin/python3 bench/paper/families_rerun.py --families bench/results/paper-families.json \
      --rerun 1 run/sweep-paper [--rerun 2 run/sweep-paper-s2 ...] --what "the handover fix" \
      --out bench/results/paper-families-rerun.md
"""
import argparse
import json
import pathlib
import shlex
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from families import CLAIMS, histories, verdict  # noqa: E402
from rate_collapse import chi2_sf  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--families", default="bench/results/paper-families.json")
    ap.add_argument("--rerun", nargs=2, action="append", required=True, metavar=("SEED", "SWEEP"),
                    help="which of the old seeds (1-based) a rerun sweep's folder holds; repeat for more seeds")
    ap.add_argument("--what", default="the change", help="what changed, for the page's text")
    ap.add_argument("--out", default="bench/results/paper-families-rerun.md")
    a = ap.parse_args()
    old = json.loads(pathlib.Path(a.families).read_text())
    y = old["yardstick"]
    sd_m, sd_s = np.sqrt(2) * y["seed_sd_final_mean"], np.sqrt(2) * y["seed_sd_final_sd"]
    lines = ["# The families rerun: before and after " + a.what, "",
             f"`/usr/bin/python3 {shlex.join(sys.argv)}`", "",
             "Each variant's runs rerun (" + ", ".join(f"seed {s}: `{d}`" for s, d in a.rerun) + f") against the same seeds in "
             f"`{a.families}`. The sd of a difference of two runs (sqrt 2 times the seed sd pooled over the variants "
             f"there): {sd_m:.3f} in the final mean AR, {sd_s:.3f} in the final sd of AR. Breaks ± the Poisson sd of the "
             "rerun's count.", "",
             "| variant | seed | breaks before → after | final mean AR before → after (change / its sd) | final sd of AR before → after (change / its sd) |",
             "|---|---|---|---|---|"]
    new, z = {}, []  # new[variant][seed index] = the rerun's history
    for name, r in old["runs"].items():
        for seed, sweep in a.rerun:
            dem, k = pathlib.Path(sweep) / name / "dem.h5", int(seed) - 1
            if not dem.is_file():
                continue
            h = new.setdefault(name, {})[k] = histories(dem)
            m0, m1 = r["mean_ar_final_seeds"][k], h["mean_ar"][-1]
            s0, s1 = r["sd_ar_final_seeds"][k], h["sd_ar"][-1]
            z += [(m1 - m0) / sd_m, (s1 - s0) / sd_s]
            lines.append(f"| {name} | {seed} | {r['events_seeds'][k]} → {h['events']} ± {np.sqrt(h['events']):.0f} | "
                         f"{m0:.3f} → {m1:.3f} ({z[-2]:+.1f}) | {s0:.3f} → {s1:.3f} ({z[-1]:+.1f}) |")
    if z:
        chi2 = float(np.sum(np.square(z)))
        p = chi2_sf(chi2, len(z))
        lines += ["", f"χ² = {chi2:.1f} on {len(z)} degrees of freedom (p = {p:.2f}; a rough test: a run's mean and sd of "
                  f"AR are not independent); the largest change is "
                  f"{max(abs(x) for x in z):.1f} sd. " +
                  ("Together the reruns are one more draw of the same families." if p >= 0.05 else
                   "The families move with " + a.what + " beyond their seed spread.")]
    several = {n: hs for n, hs in new.items() if len(hs) >= 2}
    if several:
        lines += ["", "Variants rerun in more than one seed, all old seeds against all rerun ones (mean ± sd over the "
                  "seeds; the difference over its standard error):", "",
                  "| variant | breaks before | after | final mean AR before | after | difference / its se |", "|---|---|---|---|---|---|"]
        for n, hs in several.items():
            r = old["runs"][n]
            e0, e1 = r["events_seeds"], [h["events"] for h in hs.values()]
            m0, m1 = r["mean_ar_final_seeds"], [h["mean_ar"][-1] for h in hs.values()]
            se = np.sqrt(np.var(m0, ddof=1) / len(m0) + np.var(m1, ddof=1) / len(m1))
            lines.append(f"| {n} | {np.mean(e0):.0f} ± {np.std(e0, ddof=1):.0f} | {np.mean(e1):.0f} ± {np.std(e1, ddof=1):.0f} | "
                         f"{np.mean(m0):.3f} ± {np.std(m0, ddof=1):.3f} | {np.mean(m1):.3f} ± {np.std(m1, ddof=1):.3f} | "
                         f"{(np.mean(m1) - np.mean(m0)) / se:+.1f} |")
    lines += ["", "## The claims with the rerun seeds in place of the old ones", "",
              "| claim | before | after: ours | after |", "|---|---|---|---|"]
    for family, names, claim, test in CLAIMS:
        before = next(c for c in old["claims"] if c["family"] == family)
        if not all(n in new for n in names):
            lines.append(f"| {claim} | {before['verdict']} | variants not rerun | |")
            continue
        runs = {}
        for n in names:
            seeds_m, seeds_s = list(old["runs"][n]["mean_ar_final_seeds"]), list(old["runs"][n]["sd_ar_final_seeds"])
            for k, h in new[n].items():
                seeds_m[k], seeds_s[k] = h["mean_ar"][-1], h["sd_ar"][-1]
            runs[n] = {"mean_ar": [float(np.mean(seeds_m))], "sd_ar": [float(np.mean(seeds_s))]}
        v, text = verdict(test, runs, names, y)
        lines.append(f"| {claim} | {before['verdict']} | {text} | {v} |")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    pathlib.Path(a.out).write_text(text)


if __name__ == "__main__":
    sys.exit(main())
