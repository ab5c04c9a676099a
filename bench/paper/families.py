#!/usr/bin/python3
"""The paper's parametric families (Figs. 13, 15-17) from a sweep's DEM runs, judged against the
seed-to-seed spread.

  /usr/bin/python3 bench/paper/families.py --sweep run/sweep-paper run/sweep-paper-s2 run/sweep-paper-s3 \
      --out bench/results

Each --sweep is one seed of data/workflows/sweep-paper.yaml (half-size cell; seeds 2 and 3 with
data/workflows/seed2.yaml, seed3.yaml). Each variant's final mean and sd of AR are averaged over
the seeds; the yardstick is the seed sd pooled over the variants (or, with one sweep, that of
the base scene's runs given by --seeds): a difference between variants counts where it exceeds
twice the sd of a difference of two seed means ("same" claims: agrees within twice, partly within
three times). Fig. 20's claim that the daughter law is insensitive to materials and operation is
judged the same way on each run's daughter fit (needle-extract's kernels.json: the truncated
normal's sd by maximum likelihood), over the E/σ_Y, σ_lid/σ_Y and ω families, and again with
each run's breaks split at the blades' top edge (in their sweep and above them; --cell adds
other cells' runs to that split). Writes paper-families.md, .json, .svg, -daughters.svg and
-layers.svg into --out.
"""
import argparse
import json
import pathlib
import shlex
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "needlebreak"  # the same figure gives the same file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# The paper's claims, one per family: (family, variants in the paper's order, claim, test).
CLAIMS = [
    ("initial_ar", ["ar6", "ar8", "base"], "Fig. 13: beds of AR 6, 8, 10 approach the same mean and sd of AR", "same"),
    ("modulus", ["base", "e10", "e20"], "Fig. 15: more breakage (lower mean AR) at larger E/σ_Y (2, 10, 20)", "falls"),
    ("lid", ["lid329", "base", "lid657"], "Fig. 16: more breakage at larger σ_lid/σ_Y (3.29, 4.38, 6.57e-4)", "falls"),
    ("speed", ["rpm30", "base", "rpm60"], "Fig. 17: breakage per revolution independent of ω (30, 45, 60 rpm)", "same"),
]

# Fig. 20: "the daughter distribution is insensitive to materials and operation" (section 5.4).
# Each family's variants and their labels there (the base run sits in each under its own value).
DAUGHTER_FAMILIES = [("modulus", ["base", "e10", "e20"], ["E/σ_Y 2", "E/σ_Y 10", "E/σ_Y 20"]),
                     ("lid", ["lid329", "base", "lid657"], ["σ_lid/σ_Y 3.29e-4", "4.38e-4", "6.57e-4"]),
                     ("speed", ["rpm30", "base", "rpm60"], ["30 rpm", "45 rpm", "60 rpm"])]


def daughter_fit(folder):
    """The run's daughter law from needle-extract (kernels.json), and, as a check that does not
    lean on the fit, the plain sd of the cut fraction of first-generation parents of AR 8.5-10.5."""
    k = json.loads((folder / "kernels.json").read_text())["daughters"]
    with h5py.File(folder / "dem.h5", "r") as f:
        e = f["events"]
        frac, ar, gen = e["cut_fraction"][...], e["parent_ar"][...], e["generation"][...]
    first = (gen == 1) & (ar > 8.5) & (ar < 10.5)
    return {"mean": k["mean"], "sd": k["sd"], "sd_se": k["standard_errors"]["sd"], "events": len(frac),
            "first_generation_sd": float(np.std(frac[first])) if first.sum() > 2 else None}


def family_spreads(seeded):
    """Of a quantity per variant and seed ({variant: [per seed]}): the seed sd pooled over the
    variants, twice the sd of a difference of two seed means, and each daughter family's spread
    of its variants' means."""
    seed_sd = float(np.sqrt(np.mean([np.var(v, ddof=1) for v in seeded.values()])))
    tol = float(2 * np.sqrt(2.0 / len(next(iter(seeded.values())))) * seed_sd)
    spreads = {}
    for family, variants, _ in DAUGHTER_FAMILIES:
        means = [float(np.mean(seeded[n])) for n in variants]
        spreads[family] = float(max(means) - min(means))
    return seed_sd, tol, spreads


def daughter_claim(sweeps):
    """The daughter sd per variant (mean over seeds), each family's spread against twice the sd of
    a difference of two seed means (the seed sd pooled over the families' variants)."""
    names = sorted({n for _, v, _ in DAUGHTER_FAMILIES for n in v})
    fits = {n: [daughter_fit(pathlib.Path(sw) / n) for sw in sweeps] for n in names
            if all((pathlib.Path(sw) / n / "kernels.json").is_file() for sw in sweeps)}
    if len(fits) < len(names) or len(sweeps) < 2:
        return {"family": "daughters", "claim": "Fig. 20: daughter law insensitive to materials and operation",
                "verdict": "not yet reproduced"}, fits
    seed_sd, tol, spreads = family_spreads({n: [f["sd"] for f in fits[n]] for n in names})
    parts, within = [], []
    for family, variants, labels in DAUGHTER_FAMILIES:
        sds = [float(np.mean([f["sd"] for f in fits[n]])) for n in variants]
        within.append(bool(spreads[family] <= tol))
        parts.append(f"{' / '.join(labels)}: {', '.join(f'{v:.3f}' for v in sds)}")
    text = (f"daughter sd (truncated normal, ML) {'; '.join(parts)}; twice the seed sd of a difference {tol:.3f}")
    verdict = "agrees" if all(within) else "partly" if sum(within) >= 2 else "disagrees"
    return {"family": "daughters", "claim": "Fig. 20: daughter law insensitive to materials and operation",
            "verdict": verdict, "ours": text, "families_within": dict(zip([f for f, _, _ in DAUGHTER_FAMILIES], within)),
            "seed_sd": seed_sd, "tolerance": tol}, fits


def daughter_figure(fits, path):
    fig, ax = plt.subplots(figsize=(8, 3.8))
    ticks, tick_labels, x = [], [], 0.0
    for _, variants, labels in DAUGHTER_FAMILIES:
        for n, label in zip(variants, labels):
            sd = [f["sd"] for f in fits[n]]
            ax.plot([x] * len(sd), sd, "o", color="C0", alpha=0.6, label="seeds" if x == 0 else None)
            ax.plot([x - 0.3, x + 0.3], [np.mean(sd)] * 2, color="C1", label="mean of the seeds" if x == 0 else None)
            ticks.append(x), tick_labels.append(label)
            x += 1
        x += 0.8
    ax.axhline(0.11, color="grey", ls="--", lw=1, label="paper, Fig. 20 (0.11)")
    ax.set_xticks(ticks, tick_labels, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("daughter fraction sd (ML fit)")
    ax.set_title("Fig. 20: the daughter law's width by family, half-size cell (paper: insensitive)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def blades(scene):
    """The heights of the impeller blades' lower and top edges: the lowest and highest vertex of
    the impeller's mesh (data/meshes/, by the file name the scene gives), placed as needle-dem
    places it (scale × vertex + offset, docs/scene.md)."""
    wall = next(w for w in scene["walls"] if w.get("role") == "impeller")
    mesh = pathlib.Path(__file__).resolve().parents[2] / "data" / "meshes" / pathlib.Path(wall["stl"]).name
    z = [float(line.split()[3]) for line in mesh.read_text().splitlines() if line.strip().startswith("vertex")]
    scale, dz = wall.get("scale", 1.0), wall.get("offset", [0.0, 0.0, 0.0])[2]
    return scale * min(z) + dz, scale * max(z) + dz


def layer_split(dem):
    """A run's breaks split at the blades' top edge: the plain sd of the cut fraction of the
    breaks in the blades' sweep (the cut, /events/z, below the top edge) and above it, and the
    share in the sweep; and of the breaks on the floor (the cut within one particle diameter of it)."""
    with h5py.File(dem, "r") as f:
        scene = json.loads(f["scene"]["json"][()])
        frac, z = f["events"]["cut_fraction"][...], f["events"]["z"][...]
    lower, top = blades(scene)
    floor = 2 * max(g["radius"] for g in scene["particles"])
    below, on_floor = z < top, z < floor
    return {"blade_lower_edge": lower, "blade_top": top, "floor_layer": floor, "share_in_sweep": float(below.mean()),
            "sd_in_sweep": float(np.std(frac[below])), "sd_above": float(np.std(frac[~below])),
            "share_on_floor": float(on_floor.mean()), "sd_on_floor": float(np.std(frac[on_floor])), "events": int(len(frac))}


def daughter_layers(sweeps):
    """Fig. 20's family claim again, for the breaks above the blades and those in their sweep
    apart: each run's split (layer_split), judged as daughter_claim does."""
    names = sorted({n for _, v, _ in DAUGHTER_FAMILIES for n in v})
    runs = {}
    for n in names:
        dems = [pathlib.Path(sw) / n / "dem.h5" for sw in sweeps]
        if not all(d.is_file() for d in dems):
            return None
        runs[n] = [layer_split(d) for d in dems]
    out = {"blade_top": runs[names[0]][0]["blade_top"], "runs": runs, "families": {}}
    for key in ("sd_above", "sd_in_sweep"):
        seed_sd, tol, spreads = family_spreads({n: [r[key] for r in runs[n]] for n in names})
        out["families"][key] = {"seed_sd": seed_sd, "tolerance": tol, "spreads": spreads,
                                "verdict": "agrees" if all(v <= tol for v in spreads.values()) else "disagrees"}
    return out


def layers_figure(layers, path):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [3, 2]})
    ticks, tick_labels, x = [], [], 0.0
    for _, variants, labels in DAUGHTER_FAMILIES:
        for n, label in zip(variants, labels):
            r = layers["runs"][n]
            first = x == 0
            ax.plot([x - 0.12] * len(r), [v["sd_in_sweep"] for v in r], "v", color="C3", alpha=0.7,
                    label="in the blades' sweep (seeds)" if first else None)
            ax.plot([x + 0.12] * len(r), [v["sd_above"] for v in r], "^", color="C0", alpha=0.7,
                    label="above the blades (seeds)" if first else None)
            bx.plot([x] * len(r), [v["share_in_sweep"] for v in r], "o", color="C3", alpha=0.7)
            ticks.append(x), tick_labels.append(label)
            x += 1
        x += 0.8
    ax.axhline(0.11, color="grey", ls="--", lw=1, label="paper, Fig. 20 (0.11)")
    for a in (ax, bx):
        a.set_xticks(ticks, tick_labels, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("sd of the cut fraction")
    ax.set_title(f"daughter width below and above the blades' top edge (z = {1e3 * layers['blade_top']:.1f} mm)", fontsize=9)
    ax.legend(fontsize=7)
    bx.set_ylabel("share of breaks in the blades' sweep")
    bx.set_title("where the breaks are", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def layer_lines(layers, cells, labels):
    """The markdown of the split: per variant, then the other cells given with --cell."""
    fam = layers["families"]
    lines = ["### Where the width comes from: breaks in the blades' sweep and above it", "",
             f"Each run's breaks split at the blades' top edge (z = {1e3 * layers['blade_top']:.1f} mm, the impeller "
             "mesh's highest vertex; z of the cut); plain sd of the cut fraction of all breaks. On the floor: the "
             "breaks cut within one particle diameter of the floor (a subset of those in the sweep).", "",
             "| variant | share in the sweep (per seed) | sd in the sweep (per seed) | sd above (per seed) | share on the floor | "
             "sd on the floor |", "|---|---|---|---|---|---|"]
    per = lambda rs, k: ", ".join(f"{r[k]:.3f}" for r in rs)  # noqa: E731
    for n, rs in layers["runs"].items():
        lines.append(f"| {labels[n]} | {per(rs, 'share_in_sweep')} | {per(rs, 'sd_in_sweep')} | {per(rs, 'sd_above')} | "
                     f"{per(rs, 'share_on_floor')} | {per(rs, 'sd_on_floor')} |")
    lines += ["", "| breaks | largest spread of a family's means (E/σ_Y, σ_lid/σ_Y, ω) | twice the seed sd of a difference | verdict |",
              "|---|---|---|---|"]
    for key, what in (("sd_above", "above the blades"), ("sd_in_sweep", "in the blades' sweep")):
        sp = ", ".join(f"{v:.3f}" for v in fam[key]["spreads"].values())
        lines.append(f"| {what} | {sp} | {fam[key]['tolerance']:.3f} | {fam[key]['verdict']} |")
    if cells:
        lines += ["", "Other cells (`--cell`), the same split:", "",
                  "| cell | blades' lower edge, top, mm | runs | share in the sweep | sd in the sweep | sd above | "
                  "share on the floor | sd on the floor |", "|---|---|---|---|---|---|---|---|"]
        for label, rs in cells:
            lines.append(f"| {label} | {1e3 * rs[0]['blade_lower_edge']:.1f}, {1e3 * rs[0]['blade_top']:.1f} | {len(rs)} | "
                         f"{per(rs, 'share_in_sweep')} | {per(rs, 'sd_in_sweep')} | {per(rs, 'sd_above')} | "
                         f"{per(rs, 'share_on_floor')} | {per(rs, 'sd_on_floor')} |")
    return lines + ["", "![layers](paper-families-layers.svg)", ""]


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
    """The base scene's seed spread from separate runs (used with a single sweep)."""
    finals = [histories(pathlib.Path(d) / "dem.h5") for d in seed_runs]
    m = [f["mean_ar"][-1] for f in finals]
    s = [f["sd_ar"][-1] for f in finals]
    k = np.sqrt(2.0)  # a difference of two single runs
    return {"from": "the base scene's runs " + ", ".join(str(d) for d in seed_runs) + ", for a difference of two runs",
            "final_mean_ar": m, "final_sd_ar": s, "seed_sd_final_mean": float(np.std(m, ddof=1)),
            "seed_sd_final_sd": float(np.std(s, ddof=1)),
            "sd_of_final_mean": float(k * np.std(m, ddof=1)), "sd_of_final_sd": float(k * np.std(s, ddof=1))}


def pooled(seeded):
    """The seed sd pooled over the variants, and each variant's mean over its seeds, as the
    sd of a difference of two seed means: sqrt(2/n) times the pooled sd."""
    var_m, var_s, n_min = [], [], min(len(v) for v in seeded.values())
    for runs in seeded.values():
        var_m.append(np.var([r["mean_ar"][-1] for r in runs], ddof=1))
        var_s.append(np.var([r["sd_ar"][-1] for r in runs], ddof=1))
    sd_m, sd_s = float(np.sqrt(np.mean(var_m))), float(np.sqrt(np.mean(var_s)))
    k = np.sqrt(2.0 / n_min)
    return {"from": f"the seeds' sd pooled over {len(seeded)} variants ({n_min} seeds each), for a difference of means",
            "seed_sd_final_mean": sd_m, "seed_sd_final_sd": sd_s,
            "sd_of_final_mean": float(k * sd_m), "sd_of_final_sd": float(k * sd_s)}


def averaged(runs):
    """A variant over its seeds: the histories of the first, the finals averaged."""
    out = dict(runs[0])
    out["mean_ar_final_seeds"] = [r["mean_ar"][-1] for r in runs]
    out["sd_ar_final_seeds"] = [r["sd_ar"][-1] for r in runs]
    out["mean_ar"] = runs[0]["mean_ar"][:-1] + [float(np.mean(out["mean_ar_final_seeds"]))]
    out["sd_ar"] = runs[0]["sd_ar"][:-1] + [float(np.mean(out["sd_ar_final_seeds"]))]
    out["events_seeds"] = [r["events"] for r in runs]
    return out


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


def figure(runs, spec, path):  # noqa: C901
    fig, axes = plt.subplots(1, len(CLAIMS), figsize=(4.2 * len(CLAIMS), 3.8))
    for ax, (family, names, claim, _) in zip(axes, CLAIMS):
        for n in names:
            r = runs[n]
            ax.plot(r["revolutions"], r["mean_ar"], label=spec["variants"][n]["label"])
        ax.set_xlabel("revolutions with breakage (W / 2π σ_lid/σ_Y)")
        ax.set_ylabel("mean AR")
        ax.set_title(claim.split(":")[0] + ": " + family.replace("_", " "), fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("The paper's families on the half-size cell (first seed's curves; the table averages the seeds)")
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", required=True, nargs="+", help="the sweeps' folders, one per seed (a sub-folder with dem.h5 per variant)")
    ap.add_argument("--config", default="data/workflows/sweep-paper.yaml")
    ap.add_argument("--seeds", nargs="+", default=[], help="with one sweep: run folders of the base scene with other seeds")
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--cell", nargs="+", action="append", default=[], metavar="LABEL DEM_H5",
                    help="another cell's runs for the daughter split: a label, then its dem.h5 files")
    args = ap.parse_args()
    import yaml  # Debian's python3-yaml, as snakemake needs it

    spec = yaml.safe_load(pathlib.Path(args.config).read_text())
    seeded = {}
    for n in spec["variants"]:
        found = [histories(pathlib.Path(sw) / n / "dem.h5") for sw in args.sweep if (pathlib.Path(sw) / n / "dem.h5").is_file()]
        if len(found) == len(args.sweep):
            seeded[n] = found
    runs = {n: averaged(v) for n, v in seeded.items()}
    if len(args.sweep) > 1:
        y = pooled(seeded)
    elif args.seeds:
        y = yardstick(args.seeds)
    else:
        ap.error("one sweep needs --seeds (runs of the base scene with other seeds) for the yardstick")
    out = pathlib.Path(args.out)
    results = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "yardstick": y, "runs": runs, "claims": []}
    lines = ["# The paper's parametric families on the half-size cell", "", f"`{results['command']}`", "",
             f"Sweep `{args.config}`, {len(args.sweep)} seed(s) per variant ({', '.join(args.sweep)}); yardstick: "
             f"{y['from']}: {y['sd_of_final_mean']:.3f} in the final mean AR, {y['sd_of_final_sd']:.3f} in the final sd of AR. "
             "A difference counts where it exceeds twice that.", "",
             "| claim | ours | verdict |", "|---|---|---|"]
    for family, names, claim, test in CLAIMS:
        if not all(n in runs for n in names):
            results["claims"].append({"family": family, "claim": claim, "verdict": "not yet reproduced"})
            lines.append(f"| {claim} | runs missing | not yet reproduced |")
            continue
        v, text = verdict(test, runs, names, y)
        results["claims"].append({"family": family, "claim": claim, "verdict": v, "ours": text, "variants": names})
        lines.append(f"| {claim} | {text} | {v} |")
    lines += ["", "| variant | breaks (per seed) | final mean AR (per seed) | final sd of AR (per seed) | revolutions |",
              "|---|---|---|---|---|"]
    for n, r in runs.items():
        per = lambda v: ", ".join(f"{x:.2f}" for x in v)  # noqa: E731
        lines.append(f"| {spec['variants'][n]['label']} | {', '.join(str(e) for e in r['events_seeds'])} | "
                     f"{r['mean_ar'][-1]:.3f} ({per(r['mean_ar_final_seeds'])}) | {r['sd_ar'][-1]:.3f} "
                     f"({per(r['sd_ar_final_seeds'])}) | {r['revolutions'][-1]:.2f} |")
    lines += ["", "![families](paper-families.svg)", ""]
    claim, fits = daughter_claim(args.sweep)
    results["claims"].append(claim)
    results["daughters"] = fits
    if "ours" in claim:
        lines += ["## Fig. 20: the daughter law across the families", "",
                  "| claim | ours | verdict |", "|---|---|---|", f"| {claim['claim']} | {claim['ours']} | {claim['verdict']} |", "",
                  "| variant | daughter mean (per seed) | daughter sd ± se (per seed) | plain sd, first-generation parents "
                  "AR 8.5-10.5 (per seed) |", "|---|---|---|---|"]
        for n, f in fits.items():
            means = ", ".join(f"{x['mean']:.3f}" for x in f)
            sds = ", ".join(f"{x['sd']:.3f} ± {x['sd_se']:.3f}" for x in f)
            plain = ", ".join(f"{x['first_generation_sd']:.3f}" for x in f)
            lines.append(f"| {spec['variants'][n]['label']} | {means} | {sds} | {plain} |")
        lines += ["", "![daughters](paper-families-daughters.svg)", ""]
        daughter_figure(fits, out / "paper-families-daughters.svg")
        layers = daughter_layers(args.sweep)
        if layers:
            cells = [(c[0], [layer_split(pathlib.Path(d)) for d in c[1:]]) for c in args.cell]
            labels = {n: spec["variants"][n]["label"] for n in layers["runs"]}
            lines += layer_lines(layers, cells, labels)
            layers["cells"] = [{"label": label, "runs": rs} for label, rs in cells]
            results["daughter_layers"] = layers
            layers_figure(layers, out / "paper-families-layers.svg")
    if all(all(n in runs for n in c[1]) for c in CLAIMS):
        figure(runs, spec, out / "paper-families.svg")
    (out / "paper-families.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "paper-families.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
