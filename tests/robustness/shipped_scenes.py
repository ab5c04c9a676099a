#!/usr/bin/python3
"""Every shipped scene (data/scenes/*.json), in a short variant (fewer particles, shorter
phases), through needle-dem and needle-extract: every dataset of dem.h5 is consistent (one
histogram and one series row per step, times increasing, phase indices in range, /timings
present), and needle-extract either fits it or refuses it for lack of data or of work, never
for its layout.

    shipped_scenes.py --build BUILD
"""
import argparse
import json
import pathlib
import shutil
import sys
import tempfile

import h5py
import numpy as np

import robust

SHORT = {"fill": 0.3, "phase": 0.12, "revolutions": 0.3}
# Enough particles for a bed under the lid (fewer, and the lid squeezes a lone needle against a
# blade until it blows up, which the run then reports).
COUNT = {"agitation-cell": 1000, "agitation-cell-kernels": 1000, "agitation-cell-small": 250}


def short_variant(scene, scene_path):
    """Fewer particles and shorter phases; meshes and CSVs made absolute."""
    s = json.loads(json.dumps(scene))
    for g in s["particles"]:
        if "count" in g:
            g["count"] = min(g["count"], COUNT.get(scene_path.stem, 120))
        cyl = g.get("region", {}).get("cylinder")
        if cyl:  # inserted low, so the bed has settled when the short fill ends
            cyl["z_max"] = min(cyl["z_max"], cyl["z_min"] + 0.2)
    for w in s.get("walls", []):
        if "stl" in w:
            w["stl"] = str((scene_path.parent / w["stl"]).resolve())
    for k, ph in enumerate(s["phases"]):
        limit = SHORT["fill"] if k == 0 else SHORT["phase"]
        if "duration" in ph:
            ph["duration"] = min(ph["duration"], limit)
        u = ph.get("until")
        if u:
            if "max_time" in u:
                u["max_time"] = min(u["max_time"], limit)
            if "min_time" in u:
                u["min_time"] = min(u["min_time"], 0.5 * limit)
            if "revolutions" in u:
                u["revolutions"] = min(u["revolutions"], SHORT["revolutions"])
    out = s.setdefault("output", {})
    out["histogram_every"] = min(out.get("histogram_every", 500) or 500, 500)
    out["frames_every"] = 0
    out["snapshot_every"] = 0
    return s


def consistency(dem_h5, phases):
    problems = []
    with h5py.File(dem_h5, "r") as f:
        step = f["series/step"][...]
        if np.any(np.diff(step) <= 0):
            problems.append("/series/step repeats or decreases")
        ph = f["series/phase"][...]
        if ph.min() < 0 or ph.max() >= phases:
            problems.append(f"/series/phase outside 0..{phases - 1}: {ph.min()}..{ph.max()}")
        if "histograms" in f:
            t = f["histograms/time"][...]
            if np.any(np.diff(t) <= 0):
                problems.append("/histograms/time repeats or decreases")
            if f["histograms/counts"].shape[0] != len(t):
                problems.append("/histograms/counts rows differ from /histograms/time")
        if "timings" not in f or f["timings"].attrs["pair"] <= 0:
            problems.append("/timings missing or empty")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True)
    a = ap.parse_args()
    tools = robust.Tools(a.build)
    work = pathlib.Path(tempfile.mkdtemp(prefix="needle-shipped-"))
    failures = 0
    scenes = sorted((robust.ROOT / "data" / "scenes").glob("*.json"))
    try:
        for path in scenes:
            scene = json.loads(path.read_text())
            robust.write_json(work / path.name, short_variant(scene, path))
            out = work / path.stem
            rc, text = robust.run([tools.dem, "run", path.name, "-o", path.stem, "-q", "-t", "1"], cwd=work, timeout=300)
            problems = [] if rc == 0 else [f"needle-dem exited {rc}: {text[-400:]}"]
            if rc == 0:
                problems += consistency(out / "dem.h5", len(scene["phases"]))
                rc2, text2 = robust.run([tools.extract, str(out / "dem.h5"), "-o", str(out / "kernels.json"), "-q",
                                         "--allow-sparse", "--accept-unconverged"], cwd=work)
                verdict = "fitted" if rc2 == 0 else "refused: " + text2.strip().splitlines()[-1][-160:]
                lacks_data = any(w in text2 for w in ("W stays 0", "events", "no output interval"))
                if rc2 not in (0, 2) or (rc2 == 2 and not lacks_data):
                    problems.append(f"needle-extract exited {rc2}: {text2[-400:]}")
            else:
                verdict = "not run"
            print(("ok   " if not problems else "FAIL ") + f"{path.name}: extraction {verdict}")
            for p in problems:
                print("     " + p)
            failures += bool(problems)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(scenes) - failures}/{len(scenes)} shipped scenes give consistent dem.h5 files")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
