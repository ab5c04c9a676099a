#!/usr/bin/env python3
"""Why the chalk bed's lid load falls as the breakage planes get finer (dem-chalk-compression.md):
a stick is tested for breakage only at its planes (paper section 3.2), so coarse planes read
less than its largest stress, and the stick breaks under a larger load. Two parts:

1. What a spacing reads. Sticks too strong to break (tensile strength x 1e6) under the same lid,
   their largest stress over the planes recorded every 200 steps against chalk's strength, at
   each spacing and at R/8 (the reference: planes a sixteenth of D apart). The bed's motion does
   not depend on the planes (checked: the lid load is the same at every spacing of a seed), so a
   spacing's record over R/8's is what it reads of the same state: r, the median of that ratio
   over the records in which R/8 reads between 0.5 and 2 of the strength (where breakable sticks
   begin to break), for the largest stress in the bed and for the number mean over the sticks.
2. The test. Breakable sticks with R/2 planes and the tensile strength raised by
   r(R/2)/r(spacing) (the mean's r): they break when their largest stress reaches what the
   coarse spacing needs. If under-reading makes the coarse spacings' load, their load at 70 mm
   is reached with R/2 planes too; the same seeds start from the same deposited bed, so the
   runs are compared seed by seed. 2.1D, nearly 2D but with a plane at mid-length (where 2D
   has none), tells whether that missing plane is what under-reading leaves of 2D's load.

Needs python3-h5py. Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/chalk_plane_sampling.py --build build [--seeds 10] [--jobs 2]
      [--out bench/results/dem-chalk-plane-sampling.md]
"""
import argparse
import concurrent.futures
import copy
import datetime
import json
import os
import platform
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chalk_study import DISPLACEMENTS, run_one  # noqa: E402

NAMES = {4.2: "2.1D", 4.0: "2D", 2.0: "D", 1.0: "R", 0.5: "R/2", 0.125: "R/8"}
# 2.1D: three planes, one at mid-length (0, ±21 mm on the chalk sticks); 2D: four, none there
# (±10, ±30 mm). Between them, what the plane at mid-length is worth beyond the spacing.
COARSE = (4.2, 4.0, 2.0, 1.0)
REFERENCE, FINE = 0.125, 0.5
STRESS_EVERY = 200
WINDOW = (0.5, 2.0)  # of the strength, read at R/8


def strength(scene):
    return next(m["tensile_strength"] for m in scene["materials"] if m.get("tensile_strength"))


def with_strength(scene, factor):
    s = copy.deepcopy(scene)
    for m in s["materials"]:
        if m.get("tensile_strength"):
            m["tensile_strength"] *= factor
    return s


def stress_rows(out):
    with h5py.File(os.path.join(out, "dem.h5")) as f:
        g = f["particle_stress"]
        return g["max_ratio"][:], g["mean_ratio"][:]


def readings(runs):
    """Per seed: r of each spacing against R/8, for the largest stress and the mean."""
    r = {sp: {"max": [], "mean": []} for sp in runs if sp != REFERENCE}
    for k, ref in enumerate(runs[REFERENCE]):
        if any(run["load"] != ref["load"] for sp in runs for run in [runs[sp][k]]):
            sys.exit(f"seed {k + 1}: the lid load differs between spacings; the planes moved the bed")
        ref_max, ref_mean = stress_rows(ref["out"])
        use = (ref_max >= WINDOW[0]) & (ref_max <= WINDOW[1])
        for sp in r:
            m, mean = stress_rows(runs[sp][k]["out"])
            r[sp]["max"].append(float(np.median(m[use] / ref_max[use])))
            r[sp]["mean"].append(float(np.median(mean[use] / ref_mean[use])))
    return r


def paired(a, b):
    """Mean and sd of the mean over the seeds of a − b at 70 mm."""
    d = np.array(a)[:, -1] - np.array(b)[:, -1]
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(len(d)))


def pm(values, digits=3):
    v = np.asarray(values, float)
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1):.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--scene", default="data/scenes/chalk-compression.json")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (one thread each)")
    ap.add_argument("--out", default="bench/results/dem-chalk-plane-sampling.md")
    a = ap.parse_args()
    scene = json.load(open(a.scene))
    sigma_y = strength(scene)
    seeds = range(1, a.seeds + 1)
    record = {"stress_every": STRESS_EVERY, "stress_reference": sigma_y}
    strong = with_strength(scene, 1e6)
    with tempfile.TemporaryDirectory() as work, concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        def submit(sc, sp, seed, tag, extra=None):
            return pool.submit(run_one, a.build, sc, sp, seed, work, extra, f"{tag}-seed{seed}")

        reads = {sp: [submit(strong, sp, s, f"read{sp}", record) for s in seeds] for sp in NAMES}
        reads = {sp: [f.result() for f in fs] for sp, fs in reads.items()}
        r = readings(reads)
        print("readings done", file=sys.stderr)
        factor = {sp: float(np.mean(r[FINE]["mean"]) / np.mean(r[sp]["mean"])) for sp in COARSE}
        plain = {sp: [submit(scene, sp, s, f"break{sp}") for s in seeds] for sp in COARSE + (FINE,)}
        raised = {sp: [submit(with_strength(scene, factor[sp]), FINE, s, f"raised{sp}") for s in seeds] for sp in COARSE}
        plain = {sp: [f.result()["load"] for f in fs] for sp, fs in plain.items()}
        raised = {sp: [f.result()["load"] for f in fs] for sp, fs in raised.items()}

    L = ["# Chalk compression: what coarse breakage planes read of a stick's stress", "",
         f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores, one thread per run, {a.jobs} run(s) at once. "
         f"Scene `{a.scene}`, seeds 1-{a.seeds}.",
         f"Command: `/usr/bin/python3 bench/dem/chalk_plane_sampling.py --build {a.build} --seeds {a.seeds} --jobs {a.jobs}`", "",
         "Why the lid load at 70 mm falls as the planes get finer (dem-chalk-compression.md): a stick is tested only at its "
         "planes, so coarse planes read less than its largest stress and it breaks under a larger load.", "",
         "## What a spacing reads of the same state", "",
         f"Sticks too strong to break, their largest stress over the planes recorded every {STRESS_EVERY} steps; the lid load "
         "is the same at every spacing of a seed (checked), so the records differ only in where the planes are. "
         f"Median, over the records in which R/8 planes read {WINDOW[0]}-{WINDOW[1]} of the strength, of the spacing's "
         "reading over R/8's (mean ± sd over the seeds):", "",
         "| spacing | largest stress in the bed | number mean over the sticks | strength that R/2 planes need to break as this spacing does (× σ_Y) |",
         "|---|---|---|---|"]
    for sp in COARSE + (FINE,):
        f = f"{factor[sp]:.3f}" if sp in factor else "1"
        L.append(f"| {NAMES[sp]} | {pm(r[sp]['max'])} | {pm(r[sp]['mean'])} | {f} |")
    L += ["", "## The test: R/2 planes with the strength raised", "",
          "Lid load (N, mean ± sd over the seeds):", "",
          "| run | " + " | ".join(f"{1000 * d:.0f} mm" for d in DISPLACEMENTS) + " |",
          "|---|" + "---|" * len(DISPLACEMENTS)]

    def load_row(name, loads):
        x = np.array(loads)
        return f"| {name} | " + " | ".join(f"{m:.0f} ± {s:.0f}" for m, s in zip(x.mean(0), x.std(0, ddof=1))) + " |"

    L.append(load_row("R/2", plain[FINE]))
    for sp in COARSE:
        L += [load_row(NAMES[sp], plain[sp]), load_row(f"R/2, strength × {factor[sp]:.3f}", raised[sp])]
    L += ["", "The same seed deposits the same bed, so the runs pair seed by seed: at 70 mm, each R/2 run's load less the "
          "coarse spacing's (N, mean ± sd of the mean over the seeds).", "",
          "| spacing | plain R/2 less it | R/2 with the raised strength less it | of the gap, closed by the raised strength |",
          "|---|---|---|---|"]
    # Per coarse spacing: (plain R/2 less it, raised R/2 less it), each (mean, sd of the mean).
    pairs = {sp: (paired(plain[FINE], plain[sp]), paired(raised[sp], plain[sp])) for sp in COARSE}
    closed = {sp: 1 - left[0] / gap[0] for sp, (gap, left) in pairs.items()}
    for sp, (gap, left) in pairs.items():
        L.append(f"| {NAMES[sp]} | {gap[0]:+.0f} ± {gap[1]:.0f} | {left[0]:+.0f} ± {left[1]:.0f} | {100 * closed[sp]:.0f} % |")
    L += ["", "Where the raised runs' difference is within twice its sd of the mean, reading less of the stress is the whole "
          "of that spacing's extra load; where it is not, it is the part closed."]
    for sp, (gap, left) in pairs.items():
        if abs(left[0]) <= 2 * left[1]:
            said = "the whole of it"
        elif left[0] * gap[0] > 0:
            said = f"{100 * closed[sp]:.0f} % of it; {left[0]:+.0f} ± {left[1]:.0f} N is left"
        else:
            said = f"more than the whole: the raised runs overshoot by {left[0]:+.0f} ± {left[1]:.0f} N"
        L.append(f"- {NAMES[sp]}: {said}.")
    L.append("")
    text = "\n".join(L)
    print(text)
    data = {"command": L[3], "seeds": a.seeds, "window": WINDOW, "readings": {NAMES[sp]: v for sp, v in r.items()},
            "strength_factor": {NAMES[sp]: v for sp, v in factor.items()},
            "gap_closed": {NAMES[sp]: v for sp, v in closed.items()},
            "load_70mm": {**{NAMES[sp]: [x[-1] for x in v] for sp, v in plain.items()},
                          **{f"R/2 raised to {NAMES[sp]}": [x[-1] for x in v] for sp, v in raised.items()}}}
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    open(a.out, "w").write(text)
    json.dump(data, open(os.path.splitext(a.out)[0] + ".json", "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
