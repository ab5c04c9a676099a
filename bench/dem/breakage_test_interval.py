#!/usr/bin/env python3
"""What testing for breaks every k steps costs in accuracy (breakage.test_every): the agitated
needle bed with breakage on, for several k and several initial configurations (seeds), so that
the change k makes can be set against the spread between configurations at k = 1.

Each run is the scene of breakage_overhead.py's `on` variant (fill, compress, a quarter
revolution to steady, then --revolutions with breakage on), with its own seed and test
interval; two runs at a time, one thread each. Per run: the breaks, the breaking stress over the
strength (how late a break is found: 1 at the threshold), the daughter distribution (cut
fraction: daughter over parent length) and its distance from the same seed's k = 1 run, and the
number-mean aspect ratio at the end.

Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/breakage_test_interval.py --build build [--every 1,2,4,8] [--seeds 1,2,3]
      [--revolutions 1.0] [--out bench/results/dem-breakage-test-interval.md]
The cost side is breakage_profile.py --test-every K (perf samples per closest-point search).
"""
import argparse
import concurrent.futures
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from breakage_overhead import variant, write_report  # noqa: E402

BINS = np.linspace(0.0, 1.0, 11)  # cut fraction classes of width 0.1


def scene_for(scene, seed, every, revolutions):
    s = variant(scene, "on", revolutions)
    s["seed"] = seed
    s["breakage"] = dict(s.get("breakage", {}), test_every=every)
    return s


def run_one(build, scene_dir, scene, seed, every, revolutions, work):
    tag = f"s{seed}-k{every}"
    path = os.path.join(work, f"{tag}.json")
    s = scene_for(scene, seed, every, revolutions)
    for w in s["walls"]:  # the STL relative to the scene's folder
        if w.get("type") == "mesh":
            w["stl"] = os.path.abspath(os.path.join(scene_dir, w["stl"]))
    json.dump(s, open(path, "w"), indent=1)
    out = os.path.join(work, f"out-{tag}")
    cmd = [os.path.join(build, "dem", "needle-dem"), "run", path, "-o", out, "-t", "1", "--no-frames"]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {r.returncode}): {r.stderr[-2000:]}")
    tensile = next(m["tensile_strength"] for m in s["materials"] if "tensile_strength" in m)
    shear = next((m.get("shear_strength", m["tensile_strength"]) for m in s["materials"] if "tensile_strength" in m))
    with h5py.File(os.path.join(out, "dem.h5")) as f:
        ev = f["events"]
        n = len(ev["time"])
        ratio = np.maximum(ev["sigma_max"][:] / tensile, ev["tau_max"][:] / shear) if n else np.zeros(0)
        cut = ev["cut_fraction"][:] if n else np.zeros(0)
        names = [x.decode() if isinstance(x, bytes) else x for x in f["phases/name"][:]]
        k = names.index("measure")
        return {"seed": seed, "every": every, "events": n, "ratio_mean": float(ratio.mean()) if n else float("nan"),
                "ratio_p90": float(np.percentile(ratio, 90)) if n else float("nan"),
                "cut": np.histogram(np.minimum(cut, 1 - cut), bins=np.linspace(0, 0.5, 6))[0] / max(n, 1),
                "cut_mean": float(np.minimum(cut, 1 - cut).mean()) if n else float("nan"),
                "mean_ar": float(f["histograms/mean_ar"][-1]), "fines": float(f["fines/mass_fraction"][-1]),
                "wall": float(f["phases/wall_seconds"][k]), "steps": int(f["phases/steps"][k])}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--scene", default="data/scenes/agitation-cell-small.json")
    ap.add_argument("--every", default="1,2,4,8")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--revolutions", type=float, default=1.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="bench/results/dem-breakage-test-interval.md")
    a = ap.parse_args()
    every = [int(x) for x in a.every.split(",")]
    seeds = [int(x) for x in a.seeds.split(",")]
    if 1 not in every:
        ap.error("--every must include 1 (the reference)")
    scene = json.load(open(a.scene))
    with tempfile.TemporaryDirectory() as work:
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
            futures = [pool.submit(run_one, a.build, os.path.dirname(os.path.abspath(a.scene)), scene, s, k, a.revolutions,
                                   work) for s in seeds for k in every]
            rows = [f.result() for f in futures]
    ref = {r["seed"]: r for r in rows if r["every"] == 1}
    # The spread between configurations at k = 1: each seed's distance from the others.
    spread = [0.5 * np.abs(ref[s]["cut"] - ref[t]["cut"]).sum() for s in seeds for t in seeds if s < t]
    command = " ".join(["/usr/bin/python3", "bench/dem/breakage_test_interval.py"] + sys.argv[1:])
    lines = ["# Break tests every k steps: what it costs in accuracy", "",
             f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores, one thread per run, {a.jobs} runs at a time; "
             f"scene {a.scene} (its `on` variant of breakage_overhead.py), {a.revolutions} revolution(s) with breakage "
             f"after 0.25 to steady.", f"Command: `{command}`", "",
             "| seed | k | breaks | stress at break / strength, mean | 90th percentile | shorter daughter / parent, mean | "
             "distance from k = 1 | mean AR at end | fines | measured phase wall s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = 0.5 * np.abs(r["cut"] - ref[r["seed"]]["cut"]).sum()
        lines.append(f"| {r['seed']} | {r['every']} | {r['events']} | {r['ratio_mean']:.4f} | {r['ratio_p90']:.4f} | "
                     f"{r['cut_mean']:.3f} | {d:.3f} | {r['mean_ar']:.3f} | {r['fines']:.2e} | {r['wall']:.1f} |")
    lines += ["", "Distance between seeds at k = 1 (the same measure): "
              + ", ".join(f"{x:.3f}" for x in spread) + ".", "",
              "distance: total variation between the distributions of the shorter daughter's share of the parent's "
              "length (five classes of 0.1 from 0 to 0.5), ½ Σ|p − q|. The stress at break over the strength is "
              "max(σ/σ_t, τ/τ_s) of the plane that broke: a break found late is found above 1.", ""]
    write_report("\n".join(lines), a.out)


if __name__ == "__main__":
    sys.exit(main())
