#!/usr/bin/python3
"""Paper Fig. 12 with every length scaled with the needle: D 3 mm needles in the full-size cell
scaled 1.5x as a whole, against D 2 mm in the full-size cell. Tells where the step in the sd of AR
left once the blades' floor gap scales with D (paper-fig11b-12.md, "Is it the blades' gap to the
floor?") comes from.

  /usr/bin/python3 bench/paper/fig12_scaled_cell.py \\
      --similar-cell run/sweep-sizes-similar-cell run/sweep-sizes-similar-cell-s2 run/sweep-sizes-similar-cell-s3 \\
      --heavy-cell run/sweep-sizes-heavy-cell run/sweep-sizes-heavy-cell-s2 run/sweep-sizes-heavy-cell-s3 \\
      --scaled-cell run/sweep-sizes-scaled-cell run/sweep-sizes-scaled-cell-s2 run/sweep-sizes-scaled-cell-s3 \\
      --out bench/results

--similar-cell (data/workflows/sweep-sizes-similar-cell.yaml) scales gravity and the impeller's
speed too, so that every dimensionless group of the paper's Table 3 is D 2 mm's: a complete
similarity, which must give D 2 mm's distributions, and which leaves out of the gap-scaled family
only the lengths still fixed in mm. --scaled-cell (sweep-sizes-scaled-cell.yaml) keeps g and
45 RPM, so it changes the Froude number and the lid's force against the bed's weight, two groups
the paper sets aside; --heavy-cell (sweep-sizes-heavy-cell.yaml) keeps g and the Froude number
(36.7 RPM), so it changes the second alone. The references, D 2 mm in the full-size cell and
D 3 mm there with only the floor gap scaled, are the per-seed final values in --reference (the
committed paper-fig11b-12.json, from fig11b_12.py --full-gap); their runs are not needed. Give
each family's sweeps in the reference's seed order (1, 2, 3). Writes paper-fig12-scaled-cell.md,
.json and .svg into --out.
"""
import argparse
import datetime
import json
import math
import os
import pathlib
import platform
import shlex
import sys

import h5py
import matplotlib
import numpy as np

from families import pooled, ratio  # bench/paper/families.py: pooled seed sd, σ_lid/σ_Y
from fig11b_12 import cause_row, fig12_verdict, read, scene_seed  # bench/paper/fig11b_12.py

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "needlebreak"  # the same figure gives the same file
import matplotlib.pyplot as plt  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
REFERENCE_SCENE = ROOT / "data" / "workflows" / "sizes-full-scene.json"  # the references' base scene
LABELS = {"d20": "D 2 mm, the full-size cell", "d30_gap": "D 3 mm, the floor gap scaled",
          "d30_similar": "D 3 mm, cell ×1.5, g and RPM scaled", "d30_heavy": "D 3 mm, cell ×1.5, g kept, 36.7 RPM",
          "d30_cell": "D 3 mm, cell ×1.5, g and 45 RPM"}
FAMILIES = (("d30_similar", "similar-cell"), ("d30_heavy", "heavy-cell"), ("d30_cell", "scaled-cell"))
# What each pair of scaled families tells apart: the groups of Table 3 that differ between them.
EFFECTS = (("lid_over_weight", "d30_similar", "d30_heavy", "the lid's force against the bed's weight alone"),
           ("froude", "d30_heavy", "d30_cell", "the Froude number alone"),
           ("both", "d30_similar", "d30_cell", "both groups"))


def reference(path):
    """D 2 mm and gap-scaled D 3 mm in the full-size cell, per seed: final mean and sd of AR and
    the causes' rows, from fig11b_12.py's JSON; their scenes from the base scene and the rows."""
    try:
        fam = json.loads(path.read_text())["gap"]["full-size cell"]["family"]
        out = {k: {"mean_ar": fam["final_mean_ar_seeds"][n], "sd_ar": fam["final_sd_ar_seeds"][n], "causes": fam["causes"][n]}
               for k, n in (("d20", "d20"), ("d30_gap", "d30"))}
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"fig12_scaled_cell.py: {path}: no full-size floor-gap family ({e}); expected fig11b_12.py --full-gap's JSON")
    for v in out.values():
        scene = json.loads(REFERENCE_SCENE.read_text())
        scene["particles"][0].update(radius=v["causes"][0]["diameter_mm"] / 2e3, count=v["causes"][0]["originals"])
        v["groups"] = groups(scene)
    return out


def family(sweeps, n_seeds, what):
    """A scaled family's D 3 mm runs seed by seed: histories, finals, causes' rows and the groups."""
    if len(sweeps) != n_seeds:
        sys.exit(f"fig12_scaled_cell.py: {len(sweeps)} {what} sweeps for {n_seeds} reference seeds: give one per seed")
    runs, causes = [], []
    for k, sw in enumerate(sweeps, start=1):
        dem = sw / "d30" / "dem.h5"
        if not dem.is_file():
            sys.exit(f"fig12_scaled_cell.py: {dem}: no such file (run data/workflows/sweep-sizes-{what}.yaml)")
        if scene_seed(sw / "d30") != k:
            sys.exit(f"fig12_scaled_cell.py: {dem} is seed {scene_seed(sw / 'd30')}, expected {k}: give the sweeps in seed order")
        runs.append(read(dem))
        causes.append(cause_row(sw / "d30"))
    with h5py.File(sweeps[0] / "d30" / "dem.h5", "r") as f:  # the scene the run was made with
        raw = f["scene"]["json"][()]
    scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
    return {"mean_ar": [float(r["mean_ar"][-1]) for r in runs], "sd_ar": [float(r["sd_ar"][-1]) for r in runs],
            "causes": causes, "groups": groups(scene), "histories": runs}


def groups(scene):
    """The two groups of the paper's Table 3 that a whole-cell scaling may change: the Froude number
    ω² D_c/g (ω of the first rotating phase) and the lid's force against the bed's weight,
    σ_lid D_c²/(M_p g), with M_p the needles' mass (a cylinder of L - D and two hemispheres each)."""
    cell = next(w for w in scene["walls"] if w["type"] == "cylinder" and w.get("inside", True))
    g = math.hypot(*scene.get("gravity", [0, 0, -9.81]))
    rpm = next(ph["walls"]["impeller"]["rotate"]["rpm"] for ph in scene["phases"] if "impeller" in ph.get("walls", {}))
    part = scene["particles"][0]
    density = next(m["density"] for m in scene["materials"] if m["name"] == part["material"])
    r = part["radius"]
    mass = part["count"] * density * (math.pi * r * r * (2 * r * part["aspect_ratio"] - 2 * r) + 4 / 3 * math.pi * r ** 3)
    strength = max(m.get("tensile_strength", 0) for m in scene["materials"])
    d_c = 2 * cell["radius"]
    return {"froude": (rpm * 2 * math.pi / 60) ** 2 * d_c / g, "lid_over_weight": ratio(scene) * strength * d_c ** 2 / (mass * g),
            "g": g, "rpm": rpm}


def step(lo, hi):
    """mean(hi) less mean(lo), and the sd of that difference from the seeds' sd of each (None with
    one seed)."""
    se = math.sqrt(np.var(lo, ddof=1) / len(lo) + np.var(hi, ddof=1) / len(hi)) if min(len(lo), len(hi)) > 1 else None
    return float(np.mean(hi) - np.mean(lo)), se


def bpp(setting):
    return [c["breaks_per_particle"] for c in setting["causes"]]


def steps(a, b):
    """b less a in final mean and sd of AR and in breaks per original."""
    return {"mean_ar": step(a["mean_ar"], b["mean_ar"]), "sd_ar": step(a["sd_ar"], b["sd_ar"]), "breaks": step(bpp(a), bpp(b))}


def sd_step_cause(settings, key):
    """The sd step (D 3 mm less D 2 mm) with only the floor gap scaled and in `key`'s cell; the
    verdict on what `key` scales beyond the gap as its cause, against twice the seeds' sd: the
    cause if the step vanishes and moves from the gap-scaled one, not the cause if it stays and
    does not move, else not decided by these seeds."""
    out = {"gap_scaled": steps(settings["d20"], settings["d30_gap"]), "scaled": steps(settings["d20"], settings[key])}
    (_, e0), (s1, e1) = out["gap_scaled"]["sd_ar"], out["scaled"]["sd_ar"]
    if e0 is None or e1 is None:
        out["verdict"] = "not judged (one seed)"
        return out
    out["change"] = step(settings["d30_gap"]["sd_ar"], settings[key]["sd_ar"])
    gone, moved = abs(s1) <= 2 * e1, abs(out["change"][0]) > 2 * out["change"][1]
    out["verdict"] = "the cause" if gone and moved else "not the cause" if not gone and not moved else "not decided by these seeds"
    return out


def fig12(settings, key):
    """Fig. 12's verdict on D 2 mm against `key`'s D 3 mm: the two sizes' final mean and sd of AR
    against twice the seeds' sd of a difference of means, pooled over both."""
    runs = {n: [{"mean_ar": [m], "sd_ar": [s]} for m, s in zip(settings[n]["mean_ar"], settings[n]["sd_ar"])] for n in ("d20", key)}
    p = pooled(runs)
    means = [float(np.mean(settings[n]["mean_ar"])) for n in runs]
    sds = [float(np.mean(settings[n]["sd_ar"])) for n in runs]
    tol_m, tol_s = 2 * p["sd_of_final_mean"], 2 * p["sd_of_final_sd"]
    return {"final_mean_ar": means, "final_sd_ar": sds, "tolerance_mean": tol_m, "tolerance_sd": tol_s,
            "verdict": fig12_verdict(means, sds, tol_m, tol_s)}


def group_effects(settings):
    """What changing the lid's force against the bed's weight, the Froude number, or both does to
    D 3 mm in the scaled cell: each pair of scaled families given, the second less the first, and
    whether any of the three differs by more than twice its sd from the seeds."""
    out = {}
    for name, a, b, what in EFFECTS:
        if a in settings and b in settings:
            d = steps(settings[a], settings[b])
            d["differs"] = any(se is not None and abs(v) > 2 * se for v, se in d.values())
            out[name] = {"what": what, "from": a, "to": b, **d}
    return out


def signed(gs, d=3):
    """A difference and its sd from the seeds, signed."""
    return f"{gs[0]:+.{d}f}" + (f" ± {gs[1]:.{d}f}" if gs[1] is not None else " (one seed)")


def table_lines(settings):
    each = lambda v: ", ".join(f"{x:.3f}" for x in v)  # noqa: E731
    out = ["| run | D_c/L | B/L | gap / D | Fr = ω²D_c/g | σ_lid D_c²/(M_p g) | originals | breaks per original | "
           "final mean AR (seeds) | final sd of AR (seeds) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for key, v in settings.items():
        c, g = v["causes"][0], v["groups"]
        out.append(f"| {LABELS[key]} | {c['cell_diameter_over_L']:.1f} | {c['blade_height_over_L']:.2f} | {c['blade_gap_over_D']:.2f} | "
                   f"{g['froude']:.3f} | {g['lid_over_weight']:.2f} | {c['originals']} | {np.mean(bpp(v)):.3f} | "
                   f"{np.mean(v['mean_ar']):.2f} ({each(v['mean_ar'])}) | {np.mean(v['sd_ar']):.3f} ({each(v['sd_ar'])}) |")
    return out


def verdict_lines(result):
    out = []
    for key, what in (("d30_similar", "with every group of Table 3 kept (g and RPM scaled)"),
                      ("d30_heavy", "with the cell scaled, g kept and the Froude number kept (36.7 RPM)"),
                      ("d30_cell", "with the cell scaled and g and 45 RPM kept")):
        if key not in result["fig12"]:
            continue
        f, c = result["fig12"][key], result["sd_step"][key]
        out.append(f"- Fig. 12, D 2 mm against D 3 mm {what}: **{f['verdict']}** (spreads "
                   f"{abs(f['final_mean_ar'][1] - f['final_mean_ar'][0]):.2f} and {abs(f['final_sd_ar'][1] - f['final_sd_ar'][0]):.3f} "
                   f"against twice the seeds' sd pooled over both, for a difference of two means, {f['tolerance_mean']:.2f} and "
                   f"{f['tolerance_sd']:.3f}). D 3 mm less D 2 mm: sd of AR {signed(c['scaled']['sd_ar'])} (only the floor gap "
                   f"scaled: {signed(c['gap_scaled']['sd_ar'])}), mean AR {signed(c['scaled']['mean_ar'], 2)}, breaks per original "
                   f"{signed(c['scaled']['breaks'])}.")
    if "d30_similar" in result["sd_step"] and "change" in result["sd_step"]["d30_similar"]:
        c = result["sd_step"]["d30_similar"]
        out.append(f"- The complete similarity moves D 3 mm's sd of AR by {signed(c['change'])} from the gap-scaled run: the "
                   f"lengths still fixed in mm there (the cell and the blades' height against the needle, D_c/L and B/L, and "
                   f"with them the number of needles) are **{c['verdict']}** of the sd step.")
    for e in result.get("groups", {}).values():
        g0, g1 = result["group_values"][e["from"]], result["group_values"][e["to"]]
        out.append(f"- {LABELS[e['to']]} against {LABELS[e['from']]} (Fr {g0['froude']:.2f} → {g1['froude']:.2f}, "
                   f"σ_lid D_c²/(M_p g) {g0['lid_over_weight']:.2f} → {g1['lid_over_weight']:.2f}): mean AR "
                   f"{signed(e['mean_ar'], 2)}, sd of AR {signed(e['sd_ar'])}, breaks per original {signed(e['breaks'])}: "
                   f"changing {e['what']} " + ("**changes the breakage**." if e["differs"]
                                               else "makes **no difference** within the seeds."))
    return out


def lines_for(settings, result, command):
    out = ["# Paper Fig. 12 with every length scaled with the needle", "", f"`{command}`", "",
           f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores. Each scaled run took 13-17 min on 2 threads "
           "(the sweeps' comments); their commands are the sweeps' own (data/workflows/sweep-sizes-*-cell.yaml).", "",
           "With the blades' floor gap scaled with D, the sizes of the full-size cell end at the same mean AR, but the sd of "
           "AR still grows from D 2 mm to D 3 mm ([paper-fig11b-12.md](paper-fig11b-12.md)). The cell and the blades' height "
           "stay fixed in mm along Table 5's family. Here D 3 mm needles run in the full-size cell scaled 1.5× as a whole "
           "(cell, shaft, impeller and lid; 16,200 needles; the same lid stress), so every length matches D 2 mm's in the "
           "full-size cell:", "",
           "- with gravity and the impeller's speed scaled too (g / 1.5, 30 RPM; data/workflows/sweep-sizes-similar-cell.yaml), "
           "every dimensionless group of the paper's Table 3 is D 2 mm's: a complete similarity, which must give D 2 mm's "
           "distributions, and which differs from the gap-scaled run only in the lengths fixed in mm;",
           "- with g and 45 RPM kept (data/workflows/sweep-sizes-scaled-cell.yaml), the Froude number rises 1.5× and the "
           "lid's force against the bed's weight falls 1.5×: two groups the paper sets aside (Fr as small, the lid's against "
           "the weight as ≫ 1 in real operations);",
           "- with g kept and the impeller slowed to 36.7 RPM (data/workflows/sweep-sizes-heavy-cell.yaml), the Froude "
           "number is D 2 mm's and only the lid's force against the bed's weight falls: set beside the other two, it tells "
           "the two groups apart.", "",
           "The references are the per-seed final values of paper-fig11b-12.json (seeds 1-3); the rows' groups are computed "
           "from each run's scene.", "",
           "![Fig. 12, every length scaled](paper-fig12-scaled-cell.svg)", ""]
    return out + table_lines(settings) + [""] + verdict_lines(result) + [""]


def figure(settings, path):
    """The scaled families' mean and sd of AR against W (every seed), the references' final values
    as dots at the end of the work (their histories are in paper-fig11b-12.svg), and every
    setting's final mean and sd of AR per seed."""
    fig, axes = plt.subplots(1, 4, figsize=(17, 4))
    w_end = max(float(h["work"][-1]) for v in settings.values() for h in v.get("histories", []))
    for k, (key, v) in enumerate(settings.items()):
        colour = f"C{k}"
        for ax, q, col in ((axes[0], "mean_ar", axes[2]), (axes[1], "sd_ar", axes[3])):
            if "histories" in v:
                for i, h in enumerate(v["histories"]):
                    ax.plot(h["work"], h[q], color=colour, lw=1.2 if i == 0 else 0.6, label=LABELS[key] if i == 0 else None)
            else:
                ax.plot([w_end * (1.01 + 0.01 * k)] * len(v[q]), v[q], "o", color=colour, ms=4, label=f"{LABELS[key]}, final")
            col.plot([k] * len(v[q]), v[q], "o", color=colour, alpha=0.6)
            if len(v[q]) > 1:
                col.errorbar([k + 0.15], [np.mean(v[q])], yerr=[2 * np.std(v[q], ddof=1) / np.sqrt(len(v[q]))], fmt="s",
                             color=colour, capsize=4)
    for ax, name in ((axes[0], "mean AR"), (axes[1], "sd of AR")):
        ax.set_xlabel("W since breakage began")
        ax.set_ylabel(name)
        ax.legend(fontsize=6)
    for ax, name in ((axes[2], "final mean AR"), (axes[3], "final sd of AR")):
        ax.set_xticks(range(len(settings)), [LABELS[k].replace(", ", ",\n", 1) for k in settings], fontsize=6, rotation=30, ha="right")
        ax.set_ylabel(name)
        ax.set_title(f"{name}: seeds (dots), mean ± 2 sd of the mean", fontsize=8)
    axes[0].set_title("Fig. 12: mean AR, every length scaled (lines: seeds)", fontsize=8)
    axes[1].set_title("Fig. 12: sd of AR", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--similar-cell", nargs="+", default=[], help="sweep-sizes-similar-cell.yaml's sweeps, in seed order")
    ap.add_argument("--heavy-cell", nargs="+", default=[], help="sweep-sizes-heavy-cell.yaml's sweeps, in seed order")
    ap.add_argument("--scaled-cell", nargs="+", default=[], help="sweep-sizes-scaled-cell.yaml's sweeps, in seed order")
    ap.add_argument("--reference", default="bench/results/paper-fig11b-12.json", help="fig11b_12.py --full-gap's JSON")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    given = {key: getattr(args, what.replace("-", "_")) for key, what in FAMILIES}
    if not any(given.values()):
        sys.exit("fig12_scaled_cell.py: give at least one of --similar-cell, --heavy-cell, --scaled-cell")
    settings, out = reference(pathlib.Path(args.reference)), pathlib.Path(args.out)
    n = len(settings["d20"]["mean_ar"])
    for key, what in FAMILIES:
        if given[key]:
            settings[key] = family([pathlib.Path(x) for x in given[key]], n, what)
    scaled = [k for k, _ in FAMILIES if k in settings]
    result = {"fig12": {k: fig12(settings, k) for k in scaled}, "sd_step": {k: sd_step_cause(settings, k) for k in scaled},
              "groups": group_effects(settings), "group_values": {k: v["groups"] for k, v in settings.items()}}
    command = "/usr/bin/python3 " + shlex.join(sys.argv)
    figure(settings, out / "paper-fig12-scaled-cell.svg")
    lines = lines_for(settings, result, command)
    plain = {k: {q: x for q, x in v.items() if q != "histories"} for k, v in settings.items()}
    (out / "paper-fig12-scaled-cell.json").write_text(json.dumps({"command": command, "settings": plain, **result}, indent=1) + "\n")
    (out / "paper-fig12-scaled-cell.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
