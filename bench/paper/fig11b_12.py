#!/usr/bin/python3
"""Paper Figs. 11b and 12 from the size sweep (data/workflows/sweep-sizes.yaml): breakable AR 10
needles with the (L, D) pairs of Table 5 on the half-size cell.

  /usr/bin/python3 bench/paper/fig11b_12.py --sweep run/sweep-sizes \
      --seeds run/timestep-study/f0.2-s1 run/timestep-study/f0.2-s2 run/timestep-study/f0.2-s3 --out bench/results

Fig. 12: the mean and sd of AR against W for the three sizes, which the dimensional analysis says
coincide; judged against the seed spread of the D = 2 mm bed (--seeds: runs of the default scene
with other seeds; a difference of two single runs). Fig. 11b: the distribution of the particles'
largest stress over σ_Y after 0, 1, 2 and 3 revolutions with breakage, per size (the total
variation between sizes at each time). Writes paper-fig11b-12.md, .json and .svg into --out.
"""
import argparse
import itertools
import json
import pathlib
import shlex
import sys

import h5py
import matplotlib

from families import ratio as lid_ratio  # σ_lid/σ_Y of a scene (bench/paper/families.py)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SIZES = {"d20": "D 2 mm", "d25": "D 2.5 mm", "d30": "D 3 mm"}


def read(dem):
    with h5py.File(dem, "r") as f:
        h = f["histograms"]
        W, mean, sd = h["work"][...], h["mean_ar"][...], h["sd_ar"][...]
        raw = f["scene"]["json"][()]
        scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
        out = {"work": W, "mean_ar": mean, "sd_ar": sd, "per_rev": 2 * np.pi * lid_ratio(scene)}  # W per revolution
        if "particle_stress" in f:
            g = f["particle_stress"]
            out["stress_work"], out["counts"], out["edges"] = g["work"][...], g["counts"][...], g["edges"][...]
    start = np.where(out["work"] <= 0)[0][-1]
    for k in ("work", "mean_ar", "sd_ar"):
        out[k] = out[k][start:]
    return out


def cause_row(dem):
    """What might make one size break more than another: breaks per original particle, how often a
    particle's largest stress sits above 0.8 σ_Y in the stress records, where the breaks lie
    (within 1.5 mm of the cell wall, the blade tips' gap), and the cell and blade against L."""
    with h5py.File(dem, "r") as f:
        raw = f["scene"]["json"][()]
        scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
        n0 = int(f["histograms/n_particles"][0])
        e = f["events"]
        r = np.hypot(e["x"][...], e["y"][...])
        g = f["particle_stress"] if "particle_stress" in f else None
        tail = None
        if g is not None:
            edges, counts = g["edges"][...], g["counts"][...]
            k = int(np.searchsorted(edges, 0.8))
            tail = float((counts[:, k:].sum(axis=1) + g["above_last_edge"][...]).sum() / g["n_particles"][...].sum())
    cell = next(w for w in scene["walls"] if w.get("role") != "shaft" and w["type"] == "cylinder" and w.get("inside", True))
    part = scene["particles"][0]
    length = 2 * part["radius"] * part["aspect_ratio"]
    return {"originals": n0, "breaks": int(len(r)), "breaks_per_particle": len(r) / n0, "breaks_per_particle_se": np.sqrt(len(r)) / n0,
            "stress_above_0.8": tail, "breaks_near_wall": float(np.mean(r > cell["radius"] - 1.5e-3)),
            "cell_diameter_over_L": 2 * cell["radius"] / length, "diameter_mm": 2e3 * part["radius"]}


def stress_at(r, revolution):
    """The stress distribution of the records within a tenth of a revolution of `revolution`."""
    W = r["stress_work"]
    m = np.abs(W / r["per_rev"] - revolution) <= 0.1
    c = r["counts"][m].sum(axis=0)
    return c / c.sum() if c.sum() else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", default="run/sweep-sizes")
    ap.add_argument("--seeds", nargs="+", required=True)
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    sweep, out = pathlib.Path(args.sweep), pathlib.Path(args.out)
    runs = {n: read(sweep / n / "dem.h5") for n in SIZES if (sweep / n / "dem.h5").is_file()}
    seeds = [read(pathlib.Path(s) / "dem.h5") for s in args.seeds]
    k = np.sqrt(2.0)  # a difference of two single runs
    tol_m = 2 * k * float(np.std([s["mean_ar"][-1] for s in seeds], ddof=1))
    tol_s = 2 * k * float(np.std([s["sd_ar"][-1] for s in seeds], ddof=1))
    m = [runs[n]["mean_ar"][-1] for n in runs]
    s = [runs[n]["sd_ar"][-1] for n in runs]
    verdict12 = ("agrees" if max(m) - min(m) <= tol_m and max(s) - min(s) <= tol_s else
                 "partly" if max(m) - min(m) <= 1.5 * tol_m and max(s) - min(s) <= 1.5 * tol_s else "disagrees")
    tv = {}
    for rev in (0, 1, 2, 3):
        d = {n: stress_at(r, rev) for n, r in runs.items() if "counts" in r}
        d = {n: v for n, v in d.items() if v is not None}
        if len(d) >= 2:
            tv[rev] = max(0.5 * float(np.abs(a - b).sum()) for a, b in itertools.combinations(d.values(), 2))
    means = {n: {rev: float(np.sum(stress_at(r, rev) * 0.5 * (r["edges"][1:] + r["edges"][:-1])))
                 for rev in (0, 1, 2, 3) if stress_at(r, rev) is not None} for n, r in runs.items() if "counts" in r}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for n, r in runs.items():
        axes[0].plot(r["work"], r["mean_ar"], label=SIZES[n])
        axes[1].plot(r["work"], r["sd_ar"], label=SIZES[n])
        if "counts" in r:
            e = r["edges"]
            c = 0.5 * (e[1:] + e[:-1])
            for rev, ls in zip((0, 1, 2, 3), ("-", "--", "-.", ":")):
                p = stress_at(r, rev)
                if p is not None:
                    axes[2].plot(c, p / np.diff(e), ls, color=axes[0].lines[-1].get_color(),
                                 label=f"{SIZES[n]}, rev {rev}" if n == "d20" or rev == 0 else None)
    axes[0].set_ylabel("mean AR")
    axes[1].set_ylabel("sd of AR")
    for ax in axes[:2]:
        ax.set_xlabel("W since breakage began")
        ax.legend(fontsize=8)
    axes[0].set_title("Fig. 12: mean AR, three sizes at AR 10")
    axes[1].set_title("Fig. 12: sd of AR")
    axes[2].set_xlabel("σ_p/σ_Y")
    axes[2].set_ylabel("probability density")
    axes[2].set_yscale("log")
    axes[2].set_xlim(0, 1.0)
    axes[2].set_title("Fig. 11b: stress after 0-3 revolutions")
    axes[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "paper-fig11b-12.svg")
    plt.close(fig)
    result = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "final_mean_ar": dict(zip(runs, m)),
              "final_sd_ar": dict(zip(runs, s)), "tolerance_mean": tol_m, "tolerance_sd": tol_s, "verdict_fig12": verdict12,
              "stress_tv_between_sizes": tv, "stress_mean_by_revolution": means}
    (out / "paper-fig11b-12.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = ["# Paper Figs. 11b and 12: AR 10 needles of three sizes, half-size cell", "", f"`{result['command']}`", "",
             "| size | final mean AR | final sd of AR | mean σ_p/σ_Y after 0, 1, 2, 3 revolutions |", "|---|---|---|---|"]
    for n in runs:
        ms = ", ".join(f"{v:.3f}" for v in means.get(n, {}).values())
        lines.append(f"| {SIZES[n]} | {result['final_mean_ar'][n]:.2f} | {result['final_sd_ar'][n]:.2f} | {ms} |")
    lines += ["", f"- Fig. 12, the sizes' mean and sd of AR coincide: **{verdict12}** (spreads {max(m) - min(m):.2f} and "
              f"{max(s) - min(s):.2f} against twice the sd of a difference of two seeds, {tol_m:.2f} and {tol_s:.2f}).",
              "- Fig. 11b, the largest total variation between the sizes' stress distributions after 0, 1, 2, 3 revolutions: "
              + ", ".join(f"{v:.3f}" for v in tv.values()) + " (no seed spread for it yet).", "",
              "![Figs. 11b and 12](paper-fig11b-12.svg)", ""]
    causes = {n: cause_row(sweep / n / "dem.h5") for n in runs}
    lines += ["## Looking for the cause", "",
              "| size | originals | breaks | breaks per original (± Poisson) | records above 0.8 σ_Y | breaks within 1.5 mm of the wall | D_c/L |",
              "|---|---|---|---|---|---|---|"]
    for n, c in causes.items():
        tail = "–" if c["stress_above_0.8"] is None else f"{100 * c['stress_above_0.8']:.2f} %"
        lines.append(f"| {SIZES[n]} | {c['originals']} | {c['breaks']} | {c['breaks_per_particle']:.3f} ± {c['breaks_per_particle_se']:.3f} | "
                     f"{tail} | {100 * c['breaks_near_wall']:.0f} % | {c['cell_diameter_over_L']:.1f} |")
    lines += ["", "The sizes feel the same stresses (the mean at the start, above, and the share of records above 0.8 σ_Y over the run) and "
              "break in the same places, yet the smallest breaks more per particle. Not the cause, then: the stress level, or "
              "the gap of 2 mm between the blade tips and the wall (the larger needles break as often there as the smallest). "
              "Still open: the cell against the particle (D_c/L from 5 down to 3.3 here, 10 to 6.7 in the paper's cell); the "
              "same three sizes in the full-size cell would tell.", ""]
    result["causes"] = causes
    (out / "paper-fig11b-12.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "paper-fig11b-12.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
