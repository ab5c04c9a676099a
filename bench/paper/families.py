#!/usr/bin/python3
"""The paper's parametric families (Figs. 13, 15-17) from a sweep's DEM runs, judged against the
seed-to-seed spread of the base case.

  /usr/bin/python3 bench/paper/families.py --sweep run/sweep-paper \
      --seeds run/timestep-study/f0.2-s1 run/timestep-study/f0.2-s2 run/timestep-study/f0.2-s3 \
      --out bench/results

The sweep is data/workflows/sweep-paper.yaml (half-size cell, one seed per variant); --seeds are
runs of the base scene with other seeds (the time-step study's, at the shipped time step), whose
spread in the final mean and sd of AR is the yardstick: a difference between variants counts
where it exceeds twice that sd ("same" claims: agrees within twice, partly within three times). Writes paper-families.md, .json and .svg into --out.
"""
import argparse
import json
import pathlib
import shlex
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# The paper's claims, one per family: (family, variants in the paper's order, claim, test).
CLAIMS = [
    ("initial_ar", ["ar6", "ar8", "base"], "Fig. 13: beds of AR 6, 8, 10 approach the same mean and sd of AR", "same"),
    ("modulus", ["base", "e10", "e20"], "Fig. 15: more breakage (lower mean AR) at larger E/σ_Y (2, 10, 20)", "falls"),
    ("lid", ["lid329", "base", "lid657"], "Fig. 16: more breakage at larger σ_lid/σ_Y (3.29, 4.38, 6.57e-4)", "falls"),
    ("speed", ["rpm30", "base", "rpm60"], "Fig. 17: breakage per revolution independent of ω (30, 45, 60 rpm)", "same"),
]


def histories(dem):
    """Mean and sd of AR against W and against revolutions of breakage, from /histograms."""
    with h5py.File(dem, "r") as f:
        h = f["histograms"]
        W, mean, sd = h["work"][...], h["mean_ar"][...], h["sd_ar"][...]
        scene = json.loads(f["scene"]["json"][()].decode() if isinstance(f["scene"]["json"][()], bytes) else f["scene"]["json"][()])
        events = len(f["events"]["work"]) if "events" in f else 0
    start = np.where(W <= 0)[0][-1]
    per_rev = 2 * np.pi * ratio(scene)  # W per revolution: 2π σ_lid/σ_Y whatever ω
    return {"work": W[start:].tolist(), "revolutions": (W[start:] / per_rev).tolist(), "mean_ar": mean[start:].tolist(),
            "sd_ar": sd[start:].tolist(), "events": events}


def ratio(scene):
    strength = max(m.get("tensile_strength", 0) for m in scene["materials"])
    for ph in scene["phases"]:
        servo = ph.get("walls", {}).get("lid", {}).get("servo")
        if servo:
            return servo["stress"] / strength
    raise ValueError("no lid servo in the scene")


def yardstick(seed_runs):
    finals = [histories(pathlib.Path(d) / "dem.h5") for d in seed_runs]
    m = [f["mean_ar"][-1] for f in finals]
    s = [f["sd_ar"][-1] for f in finals]
    return {"runs": [str(d) for d in seed_runs], "final_mean_ar": m, "final_sd_ar": s,
            "sd_of_final_mean": float(np.std(m, ddof=1)), "sd_of_final_sd": float(np.std(s, ddof=1))}


def verdict(test, runs, names, y):
    m = [runs[n]["mean_ar"][-1] for n in names]
    s = [runs[n]["sd_ar"][-1] for n in names]
    tol_m, tol_s = 2 * y["sd_of_final_mean"], 2 * y["sd_of_final_sd"]
    spread_m, spread_s = max(m) - min(m), max(s) - min(s)
    if test == "same":  # within twice the seed sd: agrees; within three times: partly
        ok = spread_m <= tol_m and spread_s <= tol_s
        near = spread_m <= 1.5 * tol_m and spread_s <= 1.5 * tol_s
        text = (f"final mean AR {', '.join(f'{v:.2f}' for v in m)} (spread {spread_m:.2f}), sd "
                f"{', '.join(f'{v:.2f}' for v in s)} (spread {spread_s:.2f}); twice the seed sd: {tol_m:.2f}, {tol_s:.2f}")
        return ("agrees" if ok else "partly" if near else "disagrees"), text
    steps = [m[k] - m[k + 1] for k in range(len(m) - 1)]
    ok = all(d > tol_m for d in steps)
    some = all(d > 0 for d in steps)
    text = (f"final mean AR {' > '.join(f'{v:.2f}' for v in m) if some else ', '.join(f'{v:.2f}' for v in m)}; "
            f"steps {', '.join(f'{d:.2f}' for d in steps)} against twice the seed sd {tol_m:.2f}")
    return ("agrees" if ok else "partly" if some else "disagrees"), text


def figure(runs, spec, path):
    fig, axes = plt.subplots(1, len(CLAIMS), figsize=(4.2 * len(CLAIMS), 3.8))
    for ax, (family, names, claim, _) in zip(axes, CLAIMS):
        for n in names:
            r = runs[n]
            ax.plot(r["revolutions"], r["mean_ar"], label=spec["variants"][n]["label"])
        ax.set_xlabel("revolutions with breakage (W / 2π σ_lid/σ_Y)")
        ax.set_ylabel("mean AR")
        ax.set_title(claim.split(":")[0] + ": " + family.replace("_", " "), fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("The paper's families on the half-size cell (one seed each)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", required=True, help="the sweep's folder (one sub-folder with dem.h5 per variant)")
    ap.add_argument("--config", default="data/workflows/sweep-paper.yaml")
    ap.add_argument("--seeds", nargs="+", required=True, help="run folders of the base scene with other seeds")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    import yaml  # Debian's python3-yaml, as snakemake needs it

    spec = yaml.safe_load(pathlib.Path(args.config).read_text())
    sweep = pathlib.Path(args.sweep)
    runs = {n: histories(sweep / n / "dem.h5") for n in spec["variants"] if (sweep / n / "dem.h5").is_file()}
    y = yardstick(args.seeds)
    out = pathlib.Path(args.out)
    results = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "yardstick": y, "runs": runs, "claims": []}
    lines = ["# The paper's parametric families on the half-size cell", "", f"`{results['command']}`", "",
             f"Sweep `{args.config}` (one seed per variant, {args.sweep}); yardstick: the base scene's seeds 1–3, whose "
             f"final mean AR has sd {y['sd_of_final_mean']:.3f} and final sd of AR sd {y['sd_of_final_sd']:.3f}. A difference "
             "counts where it exceeds twice that.", "",
             "| claim | ours | verdict |", "|---|---|---|"]
    for family, names, claim, test in CLAIMS:
        if not all(n in runs for n in names):
            results["claims"].append({"family": family, "claim": claim, "verdict": "not yet reproduced"})
            lines.append(f"| {claim} | runs missing | not yet reproduced |")
            continue
        v, text = verdict(test, runs, names, y)
        results["claims"].append({"family": family, "claim": claim, "verdict": v, "ours": text, "variants": names})
        lines.append(f"| {claim} | {text} | {v} |")
    lines += ["", "| variant | breaks | final mean AR | final sd of AR | revolutions |", "|---|---|---|---|---|"]
    for n, r in runs.items():
        lines.append(f"| {spec['variants'][n]['label']} | {r['events']} | {r['mean_ar'][-1]:.3f} | {r['sd_ar'][-1]:.3f} | "
                     f"{r['revolutions'][-1]:.2f} |")
    lines += ["", "![families](paper-families.svg)", ""]
    if all(all(n in runs for n in c[1]) for c in CLAIMS):
        figure(runs, spec, out / "paper-families.svg")
    (out / "paper-families.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "paper-families.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
