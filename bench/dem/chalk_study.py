#!/usr/bin/env python3
"""Uni-axial compression of chalk sticks (paper section 3.3, Figs. 5-7), on the shipped scene
data/scenes/chalk-compression.json: five initial configurations (seeds) at each breakage-plane
spacing (2D, D, R, R/2, and unbreakable sticks), run serially.

Reports, per spacing: the lid load against lid displacement (mean and sd over the seeds, the
displacement counted from first contact), the distribution of daughter length / initial length
after 70 mm (fragments, generation >= 1, in bins of 0.1, as a fraction of the fragments), its
mode, the distance of each distribution from the finest spacing's (half the L1 difference of
the mean histograms: 0 same, 1 disjoint), and the wall time of a run: what accuracy costs.
Put next to the paper: load about 1025 N near 70 mm, the distribution's mode at 0.5.

Needs python3-h5py. Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/chalk_study.py --build build [--seeds 5] [--spacings 4,2,1,0.5,0]
      [--jobs 2] [--out bench/results/dem-chalk-compression.md]
Each run uses one thread; --jobs runs that many at once (the wall times then include sharing
the machine, equally for every spacing).
"""
import argparse
import concurrent.futures
import copy
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

BINS = np.linspace(0.0, 1.0, 11)
DISPLACEMENTS = [0.010, 0.020, 0.030, 0.040, 0.050, 0.060, 0.070]


def run_one(build, scene, spacing, seed, work, breakage=None, tag=None):
    """One run; `breakage` adds keys to the scene's breakage block, `tag` names its folder."""
    s = copy.deepcopy(scene)
    s["seed"] = seed
    if spacing > 0:
        s["breakage"] = {"plane_spacing_radii": spacing, **(breakage or {})}
    else:  # unbreakable sticks: the scene without the breakage effect
        s["effects"] = [e for e in s["effects"] if e != "breakage"]
        s.pop("breakage", None)
        for p in s["phases"]:
            p.pop("breakage", None)
    s["output"] = dict(s["output"], folder="run", frames_every=0)
    tag = tag or f"sp{spacing}-seed{seed}"
    path = os.path.join(work, tag + ".json")
    json.dump(s, open(path, "w"), indent=1)
    out = os.path.join(work, "out-" + tag)
    cmd = [os.path.join(build, "dem", "needle-dem"), "run", path, "-o", out, "-t", "1", "--no-frames"]
    t0 = time.time()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.time() - t0
    with h5py.File(os.path.join(out, "dem.h5")) as f:
        se = f["series"]
        phase, z, F = se["phase"][:], se["lid_z"][:], se["lid_force"][:]
        comp = phase == 2  # the "compress" phase
        disp = np.abs(z[comp][0] - z[comp])  # the lid's travel since the phase began
        load = F[comp]
        # The load at each displacement: mean over +-1 mm (the series is sampled every 200 steps).
        at = [float(np.mean(load[np.abs(disp - d) <= 0.001])) for d in DISPLACEMENTS]
        snaps = f["snapshots"]
        last = snaps["file"][-1]
        last = last.decode() if isinstance(last, bytes) else last
    with h5py.File(os.path.join(out, last)) as g:
        L = g["particles/length"][:]
        gen = g["particles/generation"][:]
    L0 = 2 * scene["particles"][0]["radius"] * scene["particles"][0]["aspect_ratio"]
    frac = L[gen >= 1] / L0
    hist = np.histogram(frac, bins=BINS)[0].astype(float)
    return {"load": at, "hist": hist / max(hist.sum(), 1), "fragments": int((gen >= 1).sum()),
            "unbroken": int((gen == 0).sum()), "wall": wall, "final_disp": float(disp[-1]), "command": " ".join(cmd),
            "out": out}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--scene", default="data/scenes/chalk-compression.json")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--spacings", default="4,2,1,0.5,0", help="plane spacings in radii; 0: unbreakable")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (one thread each)")
    ap.add_argument("--out", default="bench/results/dem-chalk-compression.md")
    a = ap.parse_args()
    scene = json.load(open(a.scene))
    spacings = [float(x) for x in a.spacings.split(",")]
    names = {4.0: "2D", 2.0: "D", 1.0: "R", 0.5: "R/2", 0.0: "unbreakable"}
    results = {}
    with tempfile.TemporaryDirectory() as work:
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
            futures = {(sp, seed): pool.submit(run_one, a.build, scene, sp, seed, work)
                       for sp in spacings for seed in range(1, a.seeds + 1)}
            for sp in spacings:
                results[sp] = [futures[(sp, seed)].result() for seed in range(1, a.seeds + 1)]
                print(f"spacing {names.get(sp, sp)} done", file=sys.stderr)
    finest = min(sp for sp in spacings if sp > 0)
    mean_hist = {sp: np.mean([r["hist"] for r in rs], axis=0) for sp, rs in results.items()}

    L = ["# Uni-axial compression of chalk sticks (paper section 3.3, Figs. 5-7)", "",
         f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores, one thread per run, {a.jobs} run(s) at once. Scene `{a.scene}` "
         f"(300 sticks L = 80 mm, D = 10 mm, 0.2 m cylinder, lid at 0.05 m/s after first contact), seeds 1-{a.seeds}.",
         f"Command: `/usr/bin/python3 bench/dem/chalk_study.py --build {a.build} --seeds {a.seeds} --spacings {a.spacings} --jobs {a.jobs}`",
         "", "## Lid load against displacement (N, mean ± sd over the seeds)", "",
         "| spacing | " + " | ".join(f"{1000 * d:.0f} mm" for d in DISPLACEMENTS) + " |",
         "|---|" + "---|" * len(DISPLACEMENTS)]
    for sp, rs in results.items():
        loads = np.array([r["load"] for r in rs])
        L.append(f"| {names.get(sp, sp)} | " + " | ".join(f"{m:.0f} ± {s:.0f}" for m, s in zip(loads.mean(0), loads.std(0, ddof=1) if len(rs) > 1 else 0 * loads.mean(0))) + " |")
    L += ["", "Paper (Fig. 6): the load rises to about 1025 N at 70 mm.", "",
          "## Daughter length / initial length after 70 mm (fraction of the fragments, mean ± sd over the seeds)", "",
          "| spacing | " + " | ".join(f"{BINS[k]:.1f}-{BINS[k + 1]:.1f}" for k in range(len(BINS) - 1)) + " | mode | fragments | unbroken |",
          "|---|" + "---|" * (len(BINS) + 2)]
    for sp, rs in results.items():
        if sp == 0:
            continue
        H = np.array([r["hist"] for r in rs])
        m, s = H.mean(0), (H.std(0, ddof=1) if len(rs) > 1 else 0 * H.mean(0))
        mode = 0.5 * (BINS[np.argmax(m)] + BINS[np.argmax(m) + 1])
        L.append(f"| {names.get(sp, sp)} | " + " | ".join(f"{x:.3f} ± {y:.3f}" for x, y in zip(m, s)) +
                 f" | {mode:.2f} | {np.mean([r['fragments'] for r in rs]):.0f} | {np.mean([r['unbroken'] for r in rs]):.0f} |")
    L += ["", "Paper (Fig. 7): the mode is at 0.5.", "",
          "## What the plane spacing costs (Fig. 5)", "",
          f"| spacing | distance of the mean distribution from {names.get(finest, finest)}'s | wall s per run (mean) | load at 70 mm |",
          "|---|---|---|---|"]
    for sp, rs in results.items():
        d = 0.5 * np.abs(mean_hist[sp] - mean_hist[finest]).sum() if sp > 0 else float("nan")
        L.append(f"| {names.get(sp, sp)} | {d:.3f} | {np.mean([r['wall'] for r in rs]):.1f} | "
                 f"{np.mean([r['load'][-1] for r in rs]):.0f} |")
    L += ["", "Distance: half the L1 difference of the mean histograms (0: the same, 1: disjoint). The seed-to-seed "
          "spread of one histogram bin (the sd column above) is the scale below which two spacings cannot be told apart.", ""]
    text = "\n".join(L)
    print(text)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    open(a.out, "w").write(text)


if __name__ == "__main__":
    sys.exit(main())
