#!/usr/bin/python3
"""Paper Figs. 11b and 12 from the size sweep (data/workflows/sweep-sizes.yaml): breakable AR 10
needles with the (L, D) pairs of Table 5 on the half-size cell, and with --full the same family in
the full-size cell (data/workflows/sweep-sizes-full.yaml), to tell whether the small cell stands in.

  /usr/bin/python3 bench/paper/fig11b_12.py --sweep run/sweep-sizes run/sweep-sizes-s2 run/sweep-sizes-s3 \
      --full run/sweep-sizes-full run/sweep-sizes-full-s2 run/sweep-sizes-full-s3 \
      --gap run/sweep-sizes-gap run/sweep-sizes-gap-s2 run/sweep-sizes-gap-s3 \
      --full-gap run/sweep-sizes-full-gap run/sweep-sizes-full-gap-s2 run/sweep-sizes-full-gap-s3 --out bench/results

Fig. 12: the mean and sd of AR against W for the three sizes, which the dimensional analysis says
coincide. With several --sweep (the same sweep with other seeds: data/workflows/seed2.yaml), each
size's final mean and sd are averaged over the seeds and judged against the seeds' sd pooled over
the sizes; with one, against --seeds (runs of the default scene with other seeds; a difference
of two single runs). Fig. 11b: the distribution of the particles' largest stress over σ_Y after
0, 1, 2 and 3 revolutions with breakage, per size: the total variation between sizes (same
seed) against that between seeds (same size). --gap and --full-gap test one cause of the sizes'
difference: the same families with the blades' gap to the floor scaled with D
(data/workflows/sweep-sizes-gap.yaml). Writes paper-fig11b-12.md, .json and .svg (and
paper-fig11b-12-gap.svg) into --out.
"""
import argparse
import itertools
import json
import math
import pathlib
import shlex
import sys

import h5py
import matplotlib

from families import blades, pooled, ratio as lid_ratio  # bench/paper/families.py: blade edges, pooled seed sd, σ_lid/σ_Y

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "needlebreak"  # the same figure gives the same file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SIZES = {"d20": "D 2 mm", "d25": "D 2.5 mm", "d30": "D 3 mm"}
FLOOR_LAYER = 5e-3  # m: breaks this close to the floor (under and just above the blades' lower edge)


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


def cause_row(folder):
    """What might make one size break more than another: breaks per original particle, how often a
    particle's largest stress sits above 0.8 σ_Y in the stress records, where the breaks lie
    (within 1.5 mm of the cell wall, the blade tips' gap; below the blades' top edge; within 5 mm
    of the floor), and the cell and blades against L, the blades' gap to the floor against D)."""
    with h5py.File(folder / "dem.h5", "r") as f:
        raw = f["scene"]["json"][()]
        scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
        n0 = int(f["histograms/n_particles"][0])
        sorts = int(f["timings"].attrs.get("particle_sorts", 0)) if "timings" in f else 0
        e = f["events"]
        r, z = np.hypot(e["x"][...], e["y"][...]), e["z"][...]
        g = f["particle_stress"] if "particle_stress" in f else None
        tail = None
        if g is not None:
            edges, counts = g["edges"][...], g["counts"][...]
            k = int(np.searchsorted(edges, 0.8))
            tail = float((counts[:, k:].sum(axis=1) + g["above_last_edge"][...]).sum() / g["n_particles"][...].sum())
    cell = next(w for w in scene["walls"] if w.get("role") != "shaft" and w["type"] == "cylinder" and w.get("inside", True))
    part = scene["particles"][0]
    length = 2 * part["radius"] * part["aspect_ratio"]
    bottom, top = blades(scene)
    return {"originals": n0, "breaks": int(len(r)), "breaks_per_particle": len(r) / n0, "breaks_per_particle_se": np.sqrt(len(r)) / n0,
            "stress_above_0.8": tail, "breaks_near_wall": float(np.mean(r > cell["radius"] - 1.5e-3)),
            "breaks_below_blade_top_per_particle": float(np.sum(z < top)) / n0,
            "breaks_above_blade_top_per_particle": float(np.sum(z >= top)) / n0,
            "breaks_on_floor_per_particle": float(np.sum(z < FLOOR_LAYER)) / n0,
            "cell_diameter_over_L": 2 * cell["radius"] / length, "blade_height_over_L": (top - bottom) / length,
            "blade_gap_over_D": bottom / (2 * part["radius"]),
            "diameter_mm": 2e3 * part["radius"], "particle_sorts": sorts}


def stress_at(r, revolution):
    """The stress distribution of the records within a tenth of a revolution of `revolution`."""
    W = r["stress_work"]
    m = np.abs(W / r["per_rev"] - revolution) <= 0.1
    c = r["counts"][m].sum(axis=0)
    return c / c.sum() if c.sum() else None


def common_sizes(runs_by_seed):
    """The sizes every seed has."""
    return [n for n in SIZES if all(n in runs for runs in runs_by_seed)]


def labelings(labels):
    """Every distinct arrangement of the multiset `labels` (1,680 for three sizes of three seeds)."""
    counts = {x: labels.count(x) for x in dict.fromkeys(labels)}

    def rest(n):
        if n == 0:
            yield ()
            return
        for x in counts:
            if counts[x]:
                counts[x] -= 1
                for tail in rest(n - 1):
                    yield (x,) + tail
                counts[x] += 1
    yield from rest(len(labels))


def stress_test(runs_by_seed):
    """Per revolution, whether the sizes' stress distributions differ by more than the seeds':
    the mean total variation between runs of different sizes and between runs of one size (other
    seeds), and a permutation test of their difference over every relabelling of the runs by size
    (under "the size does not matter" each is as likely). Needs two seeds or more."""
    names = common_sizes(runs_by_seed)
    if len(runs_by_seed) < 2 or len(names) < 2:
        return {}
    out = {}
    for rev in (0, 1, 2, 3):
        runs = [(n, stress_at(rs[n], rev)) for rs in runs_by_seed for n in names if "counts" in rs[n]]
        if any(d is None for _, d in runs) or len(runs) < 4:
            continue
        tv = np.array([[0.5 * float(np.abs(a - b).sum()) for _, b in runs] for _, a in runs])
        pairs = list(itertools.combinations(range(len(runs)), 2))

        def gap(labels):
            cross = [tv[i, j] for i, j in pairs if labels[i] != labels[j]]
            same = [tv[i, j] for i, j in pairs if labels[i] == labels[j]]
            return float(np.mean(cross) - np.mean(same)), float(np.mean(cross)), float(np.mean(same))

        observed = tuple(n for n, _ in runs)
        g, cross, same = gap(observed)
        null = [gap(lab)[0] for lab in labelings(observed)]
        # Renaming the sizes gives the same gap: the smallest p the test can give is k!/labelings
        # (6/90 with two seeds of three sizes, 6/1,680 with three).
        p_min = math.factorial(len(set(observed))) / len(null)
        out[rev] = {"between_sizes": cross, "between_seeds": same, "p": float(np.mean([x >= g - 1e-15 for x in null])),
                    "p_min": p_min}
    return out


def stress_means(r):
    return {rev: float(np.sum(stress_at(r, rev) * 0.5 * (r["edges"][1:] + r["edges"][:-1])))
            for rev in (0, 1, 2, 3) if stress_at(r, rev) is not None}


def finals(runs_by_seed, key):
    """Each size's final value of `key` in every seed."""
    return {n: [runs[n][key][-1] for runs in runs_by_seed] for n in common_sizes(runs_by_seed)}


def single_seed_tolerance(seed_runs, key):
    """With one seed per size: twice the sd of a difference of two single runs, from runs of the
    default scene with other seeds (--seeds)."""
    return 2 * np.sqrt(2.0) * float(np.std([r[key][-1] for r in seed_runs], ddof=1))


def figure(runs_by_seed, full_by_seed, path):
    """Fig. 12's mean and sd of AR (every seed; the full-size cell's dashed) and Fig. 11b's stress
    distributions of the first half-size seed."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for k, n in enumerate(n for n in SIZES if n in runs_by_seed[0]):
        colour = f"C{k}"
        for s, runs in enumerate(runs_by_seed):
            r = runs[n]
            label = SIZES[n] if s == 0 else None
            axes[0].plot(r["work"], r["mean_ar"], color=colour, lw=1.5 if s == 0 else 0.7, label=label)
            axes[1].plot(r["work"], r["sd_ar"], color=colour, lw=1.5 if s == 0 else 0.7, label=label)
        for s, runs in enumerate(full_by_seed):
            r = runs[n]
            label = f"{SIZES[n]}, full-size cell" if s == 0 else None
            axes[0].plot(r["work"], r["mean_ar"], "--", color=colour, lw=1.5 if s == 0 else 0.7, label=label)
            axes[1].plot(r["work"], r["sd_ar"], "--", color=colour, lw=1.5 if s == 0 else 0.7, label=label)
        r = runs_by_seed[0][n]
        if "counts" in r:
            e = r["edges"]
            c = 0.5 * (e[1:] + e[:-1])
            for rev, ls in zip((0, 1, 2, 3), ("-", "--", "-.", ":")):
                p = stress_at(r, rev)
                if p is not None:
                    axes[2].plot(c, p / np.diff(e), ls, color=colour, label=f"{SIZES[n]}, rev {rev}" if n == "d20" or rev == 0 else None)
    axes[0].set_ylabel("mean AR")
    axes[1].set_ylabel("sd of AR")
    for ax in axes[:2]:
        ax.set_xlabel("W since breakage began")
        ax.legend(fontsize=8)
    seeds = (f" (half-size cell {len(runs_by_seed)} seeds" + (f", full-size {len(full_by_seed)} dashed" if full_by_seed else "")
             + ")") if len(runs_by_seed) > 1 else ""
    axes[0].set_title("Fig. 12: mean AR, three sizes at AR 10" + seeds, fontsize=9)
    axes[1].set_title("Fig. 12: sd of AR" + seeds, fontsize=9)
    axes[2].set_xlabel("σ_p/σ_Y")
    axes[2].set_ylabel("probability density")
    axes[2].set_yscale("log")
    axes[2].set_xlim(0, 1.0)
    axes[2].set_title("Fig. 11b: stress after 0-3 revolutions (first seed)")
    axes[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def folders(sweep):
    """One seed of a family: each size's run folder."""
    return {n: sweep / n for n in SIZES if (sweep / n / "dem.h5").is_file()}


def scene_seed(folder):
    with h5py.File(folder / "dem.h5", "r") as f:
        raw = f["scene"]["json"][()]
    return json.loads(raw.decode() if isinstance(raw, bytes) else raw).get("seed")


def gap_folders(gap_sweeps, size_sweeps):
    """The family with the blades' floor gap scaled with D, seed by seed: its own D 2.5 and 3 mm
    runs, and the D 2 mm run of the size family's sweep of the same seed (whose gap is the
    reference, so it is not run again)."""
    if len(gap_sweeps) != len(size_sweeps):
        sys.exit(f"fig11b_12.py: {len(gap_sweeps)} gap-scaled sweeps for {len(size_sweeps)} size sweeps: give one per seed, in the same order")
    out = []
    for gap, size in zip(gap_sweeps, size_sweeps):
        own = {n: f for n, f in folders(gap).items() if n != "d20"}
        ref = size / "d20"
        if not own or not (ref / "dem.h5").is_file():
            sys.exit(f"fig11b_12.py: {gap} needs D 2.5 or 3 mm runs and {ref}/dem.h5")
        seeds = {scene_seed(f) for f in (ref, *own.values())}
        if len(seeds) != 1:
            sys.exit(f"fig11b_12.py: {gap} and {size} are runs of different seeds ({sorted(seeds)}): give them in the same order")
        out.append({"d20": ref, **own})
    return out


def fig12_verdict(means, sds, tol_m, tol_s):
    """Fig. 12's verdict on the sizes' final means and sds of AR: agrees if both spreads are within
    the yardsticks (twice the sd of a difference), partly within 1.5 times, else disagrees."""
    spread_m, spread_s = max(means) - min(means), max(sds) - min(sds)
    return ("agrees" if spread_m <= tol_m and spread_s <= tol_s else
            "partly" if spread_m <= 1.5 * tol_m and spread_s <= 1.5 * tol_s else "disagrees")


def family(seed_folders, seed_runs=(), yardstick=None):
    """One cell's family over its seeds (each a dict of size → run folder): each size's final mean
    and sd of AR, the yardstick (twice the sd of a difference, from the seeds, else `yardstick`),
    the Fig. 12 verdict, the stress test and the causes' table."""
    runs_by_seed = [{n: read(f / "dem.h5") for n, f in fs.items()} for fs in seed_folders]
    # Twice the sd of a difference of two sizes' values: of their means over the seeds (the seeds'
    # sd pooled over the sizes), else of two single runs.
    spread, seed_sd = None, None
    if len(seed_folders) > 1:
        p = pooled({n: [runs[n] for runs in runs_by_seed] for n in common_sizes(runs_by_seed)})
        tol_m, tol_s, seed_sd = 2 * p["sd_of_final_mean"], 2 * p["sd_of_final_sd"], p["seed_sd_final_mean"]
    elif len(seed_runs) > 1:
        tol_m, tol_s = single_seed_tolerance(seed_runs, "mean_ar"), single_seed_tolerance(seed_runs, "sd_ar")
    else:
        tol_m, tol_s = yardstick
        spread = "one seed: the half-size cell's yardstick"
    fm, fs = finals(runs_by_seed, "mean_ar"), finals(runs_by_seed, "sd_ar")
    m = [float(np.mean(v)) for v in fm.values()]
    s = [float(np.mean(v)) for v in fs.values()]
    verdict12 = fig12_verdict(m, s, tol_m, tol_s)
    names = common_sizes(runs_by_seed)
    recorded = [n for n in names if all("counts" in rs[n] for rs in runs_by_seed)]
    means_seeds = {n: [stress_means(rs[n]) for rs in runs_by_seed] for n in recorded}
    causes = {n: [cause_row(fs[n]) for fs in seed_folders] for n in names}
    return {"runs_by_seed": runs_by_seed, "seeds": len(seed_folders), "final_mean_ar": dict(zip(fm, m)),
            "final_sd_ar": dict(zip(fs, s)), "final_mean_ar_seeds": fm, "final_sd_ar_seeds": fs,
            "seed_sd_final_mean": seed_sd, "tolerance_mean": tol_m, "tolerance_sd": tol_s, "tolerance_from": spread,
            "verdict_fig12": verdict12, "stress_test": stress_test(runs_by_seed),
            "stress_mean_by_revolution": {n: {rev: float(np.mean([m[rev] for m in ms])) for rev in ms[0]}
                                          for n, ms in means_seeds.items()},
            "stress_mean_by_revolution_seeds": means_seeds,
            "stress_falls": all(m[max(m)] < m[min(m)] for ms in means_seeds.values() for m in ms),
            "causes": causes,
            "breaks_per_original": {n: float(np.mean([c["breaks_per_particle"] for c in rows])) for n, rows in causes.items()}}


def size_gap(fam):
    """The smallest size's final mean AR less the largest's, and the sd of that difference from
    the seeds (None with one seed)."""
    fm = fam["final_mean_ar_seeds"]
    gap = float(np.mean(fm["d30"]) - np.mean(fm["d20"]))
    sd = None if fam["seed_sd_final_mean"] is None else fam["seed_sd_final_mean"] * np.sqrt(2.0 / fam["seeds"])
    return gap, sd


def family_lines(fam, per):
    """The table of a family's sizes and its verdicts."""
    fm, means = fam["final_mean_ar_seeds"], fam["stress_mean_by_revolution"]
    lines = [f"| size | final mean AR ({per}) | final sd of AR | mean σ_p/σ_Y after 0, 1, 2, 3 revolutions ({per}) |",
             "|---|---|---|---|"]
    for n in fm:
        ms = ", ".join(f"{v:.3f}" for v in means.get(n, {}).values())
        each = f" ({', '.join(f'{x:.2f}' for x in fm[n])})" if fam["seeds"] > 1 else ""
        lines.append(f"| {SIZES[n]} | {fam['final_mean_ar'][n]:.2f}{each} | {fam['final_sd_ar'][n]:.2f} | {ms} |")
    m, s = list(fam["final_mean_ar"].values()), list(fam["final_sd_ar"].values())
    yard = fam["tolerance_from"] or ("the seeds' sd pooled over the sizes, for a difference of two means" if fam["seeds"] > 1
                                     else "the sd of a difference of two seeds")
    test = fam["stress_test"]
    if test:
        stress_line = ("- Fig. 11b, the mean total variation between the stress distributions of runs of different sizes after "
                       "0, 1, 2, 3 revolutions: " + ", ".join(f"{v['between_sizes']:.3f}" for v in test.values())
                       + "; between seeds of one size " + ", ".join(f"{v['between_seeds']:.3f}" for v in test.values())
                       + "; permutation p of the difference " + ", ".join(f"{v['p']:.2f}" for v in test.values())
                       + f" (the smallest p these seeds allow: {min(v['p_min'] for v in test.values()):.3f})"
                       + f". The mean stress falls from 0 to 3 revolutions in {'every run' if fam['stress_falls'] else 'not every run'}.")
    else:
        stress_line = "- Fig. 11b: no seed spread for it (one seed)."
    return lines + ["", f"- Fig. 12, the sizes' mean and sd of AR coincide: **{fam['verdict_fig12']}** (spreads "
                    f"{max(m) - min(m):.2f} and {max(s) - min(s):.2f} against twice {yard}, {fam['tolerance_mean']:.2f} "
                    f"and {fam['tolerance_sd']:.2f}).", stress_line]


def cause_lines(fam):
    lines = ["| size | seed | originals | breaks | breaks per original (± Poisson) | of them within 5 mm of the floor | "
             "below / above the blades' top | records above 0.8 σ_Y | breaks within 1.5 mm of the wall | D_c/L | B/L | "
             "blades' gap to the floor / D |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n, rows in fam["causes"].items():
        for k, c in enumerate(rows):
            tail = "–" if c["stress_above_0.8"] is None else f"{100 * c['stress_above_0.8']:.2f} %"
            lines.append(f"| {SIZES[n]} | {k + 1} | {c['originals']} | {c['breaks']} | {c['breaks_per_particle']:.3f} ± "
                         f"{c['breaks_per_particle_se']:.3f} | {c['breaks_on_floor_per_particle']:.3f} | "
                         f"{c['breaks_below_blade_top_per_particle']:.3f} / {c['breaks_above_blade_top_per_particle']:.3f} | "
                         f"{tail} | {100 * c['breaks_near_wall']:.0f} % | {c['cell_diameter_over_L']:.1f} | "
                         f"{c['blade_height_over_L']:.2f} | {c['blade_gap_over_D']:.2f} |")
    sorted_runs = [f"{SIZES[n]} seed {k + 1}" for n, rows in fam["causes"].items() for k, c in enumerate(rows) if c["particle_sorts"]]
    sort_line = ([f"Renumbered in space as they ran (needle-dem does so from 10,000 particles; the kernels do not depend on "
                  f"it, dem-spatial-sort.md): {', '.join(sorted_runs)}."] if sorted_runs else [])
    return lines + ["", "Breaks per original, mean over the seeds: "
                    + ", ".join(f"{SIZES[n]} {v:.3f}" for n, v in fam["breaks_per_original"].items()) + "."] + sort_line


def cell_lines(half, full):
    """Whether the half-size cell stands in for the full one: each size's final mean AR in the two
    cells, and the size gap (D 3 mm less D 2 mm) in each, against the seeds' spread."""
    lines = ["| size | final mean AR, half-size cell | full-size cell | full − half (± sd from the seeds) | breaks per original, half | full |",
             "|---|---|---|---|---|---|"]
    out = {}
    for n in full["final_mean_ar"]:
        d = full["final_mean_ar"][n] - half["final_mean_ar"][n]
        sds = [f["seed_sd_final_mean"] / np.sqrt(f["seeds"]) for f in (half, full) if f["seed_sd_final_mean"] is not None]
        sd = float(np.sqrt(sum(x * x for x in sds))) if len(sds) == 2 else None
        out[n] = {"difference": d, "sd": sd}
        lines.append(f"| {SIZES[n]} | {half['final_mean_ar'][n]:.2f} | {full['final_mean_ar'][n]:.2f} | {d:+.2f}"
                     + (f" ± {sd:.2f}" if sd is not None else "") + f" | {half['breaks_per_original'][n]:.3f} | "
                     f"{full['breaks_per_original'][n]:.3f} |")
    gh, sh = size_gap(half)
    gf, sf = size_gap(full)
    out["size_gap"] = {"half": gh, "half_sd": sh, "full": gf, "full_sd": sf}
    fmt = lambda g, s: f"{g:+.2f}" + (f" ± {s:.2f}" if s is not None else " (one seed)")  # noqa: E731
    lines += ["", f"The size gap, final mean AR of D 3 mm less that of D 2 mm: {fmt(gh, sh)} in the half-size cell, "
              f"{fmt(gf, sf)} in the full-size cell."]
    for name, fam in (("half-size", half), ("full-size", full)):
        share = floor_share(fam)
        out[f"floor_share_{name}"] = share
        lines.append(f"- {name} cell: breaks per original, D 3 mm less D 2 mm, {share['all']:+.3f}, of which "
                     f"{share['floor']:+.3f} ({100 * share['floor'] / share['all']:.0f} %) within 5 mm of the floor.")
    return lines, out


def conclusion_lines(half, full, cells):
    """What the two cells say together, from their numbers."""
    gh, gf = cells["size_gap"]["half"], cells["size_gap"]["full"]
    sh, sf = cells["floor_share_half-size"], cells["floor_share_full-size"]
    gap = lambda fam: ", ".join(f"{c[0]['blade_gap_over_D']:.2f}" for c in fam["causes"].values())  # noqa: E731
    turn = "changes sign" if gh * gf < 0 else "keeps its sign"
    first = lambda fam: next(iter(fam["causes"].values()))[0]  # noqa: E731
    mm = lambda fam: first(fam)["blade_gap_over_D"] * first(fam)["diameter_mm"]  # noqa: E731
    return [f"The size gap {turn} from the half-size cell to the full-size one, so the small cell does not stand in "
            f"for this family. In both cells most of the difference in breaks per original lies within 5 mm of the floor "
            f"({100 * sh['floor'] / sh['all']:.0f} % half-size, {100 * sf['floor'] / sf['all']:.0f} % full-size), where "
            f"the blades pass over the floor with a gap fixed in millimetres ({mm(half):.1f} mm in the half-size cell, "
            f"{mm(full):.1f} mm in the full-size one): the gap over D runs {gap(half)} (half-size) and {gap(full)} (full-size) along the family. "
            "Table 2 of the paper has no such length, and Table 5's pairs do not scale it, so the dimensional analysis "
            "does not hold it fixed; D_c/D, which it sets aside as large, varies too.", ""]


def floor_share(fam):
    """How much of the difference in breaks per original between the largest and the smallest
    size lies within FLOOR_LAYER of the floor (means over the seeds)."""
    return {"all": per_seed_gap(fam, "breaks_per_particle")[0], "floor": per_seed_gap(fam, "breaks_on_floor_per_particle")[0]}


def per_seed_gap(fam, key):
    """D 3 mm less D 2 mm in `key` of the causes' table, seed by seed: its mean and the sd of that
    mean (None with one seed)."""
    d = [a[key] - b[key] for a, b in zip(fam["causes"]["d30"], fam["causes"]["d20"])]
    return float(np.mean(d)), (float(np.std(d, ddof=1) / np.sqrt(len(d))) if len(d) > 1 else None)


def gap_summary(fixed, scaled):
    """The size gap (D 3 mm less D 2 mm) in breaks per original, in those within 5 mm of the floor
    and in final mean AR, with the blades' floor gap fixed in mm and scaled with D, and how much of
    it scaling removes; the verdict on the floor gap as its cause, against twice the seeds' sd: the
    cause if no size gap in breaks is left, part of it if the gap shrinks by more than twice the
    sd of the change, else not the cause."""
    out = {}
    for name, fam in (("fixed", fixed), ("scaled", scaled)):
        out[name] = {"breaks": per_seed_gap(fam, "breaks_per_particle"), "floor": per_seed_gap(fam, "breaks_on_floor_per_particle"),
                     "mean_ar": size_gap(fam), "gap_over_D": [fam["causes"][n][0]["blade_gap_over_D"] for n in fam["causes"]]}
    (g0, s0), (g1, s1) = out["fixed"]["breaks"], out["scaled"]["breaks"]
    out["removed"] = 1.0 - g1 / g0
    if s0 is None or s1 is None:
        out["verdict"] = "not judged (one seed)"
    elif abs(g1) <= 2 * s1:
        out["verdict"] = "the cause"
    elif abs(g1) < abs(g0) and abs(g1 - g0) > 2 * np.hypot(s0, s1):
        out["verdict"] = "part of the cause"
    else:
        out["verdict"] = "not the cause"
    return out


def gap_lines(cell, fixed, scaled, summary, per):
    """A cell's floor-gap test: each size's breaks and final mean AR with the gap fixed and scaled,
    then the size gaps and the verdict."""
    lines = ["| size | blades' gap / D, fixed → scaled | breaks per original, fixed | scaled | of them within 5 mm of the "
             "floor, fixed | scaled | final mean AR, fixed | scaled |", "|---|---|---|---|---|---|---|---|"]
    mean = lambda fam, n, k: float(np.mean([c[k] for c in fam["causes"][n]]))  # noqa: E731
    for n in scaled["causes"]:
        lines.append(f"| {SIZES[n]} | {fixed['causes'][n][0]['blade_gap_over_D']:.2f} → {scaled['causes'][n][0]['blade_gap_over_D']:.2f} | "
                     f"{mean(fixed, n, 'breaks_per_particle'):.3f} | {mean(scaled, n, 'breaks_per_particle'):.3f} | "
                     f"{mean(fixed, n, 'breaks_on_floor_per_particle'):.3f} | {mean(scaled, n, 'breaks_on_floor_per_particle'):.3f} | "
                     f"{fixed['final_mean_ar'][n]:.2f} | {scaled['final_mean_ar'][n]:.2f} |")
    fmt = lambda gs, d=3: f"{gs[0]:+.{d}f}" + (f" ± {gs[1]:.{d}f}" if gs[1] is not None else " (one seed)")  # noqa: E731
    f, s = summary["fixed"], summary["scaled"]
    lines += ["", f"D 3 mm less D 2 mm ({per}, ± the sd of that mean from the seeds), the gap fixed → scaled: breaks per "
              f"original {fmt(f['breaks'])} → {fmt(s['breaks'])}; within 5 mm of the floor {fmt(f['floor'])} → "
              f"{fmt(s['floor'])}; final mean AR {fmt(f['mean_ar'], 2)} → {fmt(s['mean_ar'], 2)}.",
              f"- Scaling the blades' gap to the floor with D removes {100 * summary['removed']:.0f} % of the size gap in "
              f"breaks per original in the {cell} (of its part within 5 mm of the floor, "
              f"{100 * (1 - s['floor'][0] / f['floor'][0]):.0f} %): the floor gap is **{summary['verdict']}**."]
    return lines + [""] + family_lines(scaled, per)


def gap_figure(pairs, path):
    """Breaks per original (all, and those within 5 mm of the floor) and final mean AR against D,
    the blades' floor gap fixed in mm (solid) and scaled with D (dashed), each seed a dot, per cell."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for k, (cell, fixed, scaled) in enumerate(pairs):
        for fam, ls, mk, how in ((fixed, "-", "o", "gap fixed in mm"), (scaled, "--", "s", "gap scaled with D")):
            names = [n for n in SIZES if n in fam["causes"]]
            d = [fam["causes"][n][0]["diameter_mm"] for n in names]
            bpp = [[c["breaks_per_particle"] for c in fam["causes"][n]] for n in names]
            floor = [[c["breaks_on_floor_per_particle"] for c in fam["causes"][n]] for n in names]
            ar = [fam["final_mean_ar_seeds"][n] for n in names]
            for ax, ys in ((axes[0], bpp), (axes[1], floor), (axes[2], ar)):
                ax.plot(d, [np.mean(y) for y in ys], ls, marker=mk, color=f"C{k}", label=f"{cell}, {how}")
                for x, y in zip(d, ys):
                    ax.plot([x] * len(y), y, ".", color=f"C{k}", alpha=0.5, ms=4)
    axes[0].set_ylabel("breaks per original needle")
    axes[1].set_ylabel("breaks within 5 mm of the floor per original")
    axes[2].set_ylabel("final mean AR")
    for ax in axes:
        ax.set_xlabel("D (mm), AR 10")
        ax.legend(fontsize=7)
    axes[0].set_title("Breaks per original: the blades' floor gap fixed or scaled with D", fontsize=9)
    axes[1].set_title("Of them within 5 mm of the floor", fontsize=9)
    axes[2].set_title("Final mean AR (Fig. 12's end point); dots: seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def gap_section(gaps):
    """The floor-gap test of each cell given: its lines and its numbers."""
    lines = ["## Is it the blades' gap to the floor?", "",
             "The same families with the impeller raised for D 2.5 and 3 mm so that its lower edge clears the floor by "
             "the fraction of D it clears for D 2 mm (data/workflows/sweep-sizes-gap.yaml, sweep-sizes-full-gap.yaml; "
             "D 2 mm is the size family's own run of each seed). If the gap makes the size gap, scaling it removes it.", "",
             "![The floor gap test](paper-fig11b-12-gap.svg)", ""]
    numbers = {}
    for cell, fixed, scaled in gaps:
        summary = gap_summary(fixed, scaled)
        per = f"mean of {scaled['seeds']} seeds" if scaled["seeds"] > 1 else "one seed"
        lines += [f"### The {cell}", ""] + gap_lines(cell, fixed, scaled, summary, per) + [""]
        numbers[cell] = {**summary, "family": {k: v for k, v in scaled.items() if k != "runs_by_seed"}}
    return lines, numbers


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", nargs="+", default=["run/sweep-sizes"], help="the size sweep; repeat with other seeds")
    ap.add_argument("--seeds", nargs="+", default=[], help="with one --sweep: runs of the default scene with other seeds")
    ap.add_argument("--full", nargs="+", default=[], help="the same family in the full-size cell "
                    "(data/workflows/sweep-sizes-full.yaml), one folder per seed")
    ap.add_argument("--gap", nargs="+", default=[], help="the half-size family with the blades' floor gap scaled with D "
                    "(data/workflows/sweep-sizes-gap.yaml), one folder per seed in --sweep's order")
    ap.add_argument("--full-gap", nargs="+", default=[], help="the same in the full-size cell "
                    "(data/workflows/sweep-sizes-full-gap.yaml), in --full's order")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    sweeps, out = [pathlib.Path(x) for x in args.sweep], pathlib.Path(args.out)
    if len(sweeps) == 1 and len(args.seeds) < 2:
        sys.exit("fig11b_12.py: with one --sweep, give --seeds (at least two runs of the default scene)")
    half = family([folders(sw) for sw in sweeps], [read(pathlib.Path(x) / "dem.h5") for x in args.seeds])
    full_sweeps = [pathlib.Path(x) for x in args.full]
    full = family([folders(sw) for sw in full_sweeps], yardstick=(half["tolerance_mean"], half["tolerance_sd"])) \
        if args.full else None
    if args.full_gap and not full:
        sys.exit("fig11b_12.py: --full-gap needs --full")
    gaps = []  # (cell, the family with the gap fixed, the family with it scaled)
    for cell, fixed, given, size_sweeps in (("half-size cell", half, args.gap, sweeps), ("full-size cell", full, args.full_gap, full_sweeps)):
        if given:
            scaled = family(gap_folders([pathlib.Path(x) for x in given], size_sweeps), yardstick=(half["tolerance_mean"], half["tolerance_sd"]))
            gaps.append((cell, fixed, scaled))
    figure(half["runs_by_seed"], full["runs_by_seed"] if full else [], out / "paper-fig11b-12.svg")
    command = "/usr/bin/python3 " + shlex.join(sys.argv)
    result = {"command": command, **{k: v for k, v in half.items() if k != "runs_by_seed"}}
    per = f"mean of {len(sweeps)} seeds" if len(sweeps) > 1 else "one seed"
    lines = ["# Paper Figs. 11b and 12: AR 10 needles of three sizes", "", f"`{command}`", "",
             "## The half-size cell (data/workflows/sweep-sizes.yaml)", ""]
    lines += family_lines(half, per) + ["", "![Figs. 11b and 12](paper-fig11b-12.svg)", ""]
    lines += ["### Looking for the cause", ""] + cause_lines(half)
    start = [v[0] for v in half["stress_mean_by_revolution"].values() if 0 in v]
    lines += ["", f"At the start of breakage the sizes feel the same stresses (mean σ_p/σ_Y {min(start):.3f}–{max(start):.3f}), "
              "yet the smaller needles break more per original. Left: the cell "
              "and the blades against the particle (D_c/L from 5 down to 3.3 here, 10 to 6.7 in the paper's cell; blades "
              "12.5 mm high here, 25 mm there), " + ("which the full-size family below tests." if args.full
                                                    else "which the full-size family would test."), ""]
    if full:
        fper = f"mean of {full['seeds']} seeds" if full["seeds"] > 1 else "one seed"
        lines += ["## The full-size cell (data/workflows/sweep-sizes-full.yaml)", "",
                  "The same needles, counts eight times larger (the solid volume of 16,200 needles of D = 2 mm), the "
                  "same phases; in the figure, dashed.", ""]
        lines += family_lines(full, fper) + [""] + cause_lines(full) + ["", "### Can the half-size cell stand in?", ""]
        cl, result["cells"] = cell_lines(half, full)
        lines += cl + [""] + conclusion_lines(half, full, result["cells"])
        result["full"] = {k: v for k, v in full.items() if k != "runs_by_seed"}
    if gaps:
        gap_figure(gaps, out / "paper-fig11b-12-gap.svg")
        gl, result["gap"] = gap_section(gaps)
        lines += gl
    (out / "paper-fig11b-12.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "paper-fig11b-12.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
