#!/usr/bin/python3
"""Paper Fig. 11a from the stress sweep (data/workflows/sweep-stress.yaml): the time-averaged
distribution of the particles' largest internal stress over σ_Y for unbreakable needles of
AR 4, 6, 8, 10 with the (L, D) pairs of Table 5, and the two claims it carries: the distribution
depends on AR alone (not on L and D at that AR), and the stress falls as AR falls.

  /usr/bin/python3 bench/paper/fig11_stress.py --sweep run/sweep-stress --out bench/results

"The same" is judged against the seed spread: the total variation between the distributions of
two (L, D) pairs of one AR is set beside that between seeds of one (L, D) pair.
Writes paper-fig11.md, .json and .svg into --out.
"""
import argparse
import itertools
import json
import pathlib
import shlex
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ARS = (4, 6, 8, 10)
DS = ("20", "25", "30")  # mm x 10


def distribution(dem):
    """The record's histogram summed over its rows (a time average), normalised, and the mean ratio."""
    with h5py.File(dem, "r") as f:
        g = f["particle_stress"]
        counts, edges = g["counts"][...], g["edges"][...]
        mean = float(np.mean(g["mean_ratio"][...]))
        above = float(np.sum(g["above_last_edge"][...]))
    total = counts.sum() + above
    return {"edges": edges.tolist(), "share": (counts.sum(axis=0) / total).tolist(), "mean_ratio": mean,
            "rows": int(counts.shape[0]), "above_last_edge_share": above / total}


def tv(a, b):
    return 0.5 * float(np.sum(np.abs(np.array(a["share"]) - np.array(b["share"]))))


def figure(runs, path):
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    colours = dict(zip(ARS, ("tab:blue", "tab:orange", "tab:green", "tab:red")))
    styles = dict(zip(DS, ("-", "--", ":")))
    for ar in ARS:
        for d in DS:
            r = runs.get(f"ar{ar}-d{d}")
            if not r:
                continue
            e = np.array(r["edges"])
            c = 0.5 * (e[1:] + e[:-1])
            ax.plot(c, np.array(r["share"]) / np.diff(e), styles[d], color=colours[ar],
                    label=f"AR {ar}, D {int(d) / 10:g} mm")
    ax.set_xlabel("σ_p/σ_Y (largest tensile stress over a particle's planes)")
    ax.set_ylabel("probability density (time average over 3 revolutions)")
    ax.set_yscale("log")
    ax.set_xlim(0, 0.6)
    ax.set_title("Fig. 11a on the half-size cell: unbreakable needles")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", default="run/sweep-stress")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    sweep, out = pathlib.Path(args.sweep), pathlib.Path(args.out)
    runs = {d.name: distribution(d / "dem.h5") for d in sorted(sweep.iterdir()) if (d / "dem.h5").is_file()}
    if not runs:
        sys.exit(f"fig11_stress: no run/dem.h5 under {sweep}")
    seeds = {}
    for ar in ARS:  # the seed spread: total variation between seeds of one (L, D) pair
        group = [runs[n] for n in (f"ar{ar}-d20", f"ar{ar}-d20-s2", f"ar{ar}-d20-s3") if n in runs]
        if len(group) >= 2:
            seeds[ar] = max(tv(a, b) for a, b in itertools.combinations(group, 2))
    seed_tv = max(seeds.values()) if seeds else None
    per_ar, lines = {}, []
    for ar in ARS:
        group = {d: runs[f"ar{ar}-d{d}"] for d in DS if f"ar{ar}-d{d}" in runs}
        if len(group) < 2:
            continue
        pair_tv = max(tv(a, b) for a, b in itertools.combinations(group.values(), 2))
        per_ar[ar] = {"pair_tv_max": pair_tv, "mean_ratio": {d: g["mean_ratio"] for d, g in group.items()}}
    verdict_same = None
    if per_ar and seed_tv is not None:
        worst = max(v["pair_tv_max"] for v in per_ar.values())
        verdict_same = "agrees" if worst <= 2 * seed_tv else "partly" if worst <= 3 * seed_tv else "disagrees"
    means = {ar: float(np.mean(list(v["mean_ratio"].values()))) for ar, v in per_ar.items()}
    ordered = [means[a] for a in ARS if a in means]
    verdict_falls = (None if len(ordered) < 2 else
                     "agrees" if all(x < y for x, y in zip(ordered, ordered[1:])) else "disagrees")
    result = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "runs": runs, "seed_tv_max": seeds, "per_ar": per_ar,
              "mean_ratio_by_ar": means, "claims": {"same_per_ar": verdict_same, "falls_with_ar": verdict_falls}}
    lines += ["# Paper Fig. 11a: the stress of unbreakable needles by AR and (L, D), half-size cell", "",
              f"`{result['command']}` on the runs of `data/workflows/sweep-stress.yaml`. σ_p: each particle's largest tensile "
              "stress over its planes (Eq. 3), every 400 steps over 3 revolutions after 2 to steady (`breakage.stress_every`).", "",
              "| AR | mean σ_p/σ_Y at D = 2, 2.5, 3 mm | largest total variation between the (L, D) pairs | between seeds (D = 2 mm) |",
              "|---|---|---|---|"]
    for ar, v in per_ar.items():
        ms = ", ".join(f"{m:.4f}" for m in v["mean_ratio"].values())
        lines.append(f"| {ar} | {ms} | {v['pair_tv_max']:.3f} | {seeds.get(ar, float('nan')):.3f} |")
    lines += ["", f"- Same distribution at one AR whatever L and D: **{verdict_same}** (the pairs' largest total variation "
              f"against twice the seeds' {seed_tv if seed_tv is None else round(seed_tv, 3)}).",
              f"- The stress falls as AR falls: **{verdict_falls}** (mean σ_p/σ_Y "
              + ", ".join(f"AR {a}: {means[a]:.4f}" for a in ARS if a in means) + ").", "", "![Fig. 11a](paper-fig11.svg)", ""]
    figure(runs, out / "paper-fig11.svg")
    (out / "paper-fig11.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "paper-fig11.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
