#!/usr/bin/python3
"""Same bits: two builds of needle-dem give identical datasets on the shipped scenes and the
LIGGGHTS sphere beds, with one thread and with two (a refactor must not move a trajectory).

  /usr/bin/python3 bench/dem/same_bits.py --build build --reference build-ref [--scenes ...] [--threads 1 2]
      [--liggghts-beds ../shared/bench/liggghts] [--ignore /series/neighbor_skin]
  /usr/bin/python3 bench/dem/same_bits.py --compare A/dem.h5 B/dem.h5

With --reference, each scene runs in a short variant (fewer particles, shorter phases, as
tests/robustness/shipped_scenes.py makes them) with both builds and every thread count, and
every dataset of the two dem.h5 must be equal bit for bit (with --liggghts-beds, also the shared
LIGGGHTS sphere beds of 2,000 and 8,000 spheres and the 2,000-needle AR 10 bed of
bench/dem/liggghts_compare.py, each for a few thousand steps), except those that time or describe
the run: /timings, /provenance, /memory (capacities), the phases' wall times, the created-at
and command-line attributes. --compare checks two existing files the same way. Exit status 1 on a difference.
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
SKIP_GROUPS = ("/timings", "/provenance", "/memory")
SKIP_DATASETS = {"/phases/wall_seconds", "/phases/particle_steps_per_second"}  # wall-clock timings
SKIP_ATTRS = {"created_utc", "command_line"}


def datasets(path):
    """{name: array} of every dataset outside SKIP_GROUPS, and {name@attr: value} of attributes."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            full = "/" + name
            if any(full == g or full.startswith(g + "/") for g in SKIP_GROUPS):
                return
            if isinstance(obj, h5py.Dataset) and full not in SKIP_DATASETS:
                out[full] = obj[()]
            for k, v in obj.attrs.items():
                if k not in SKIP_ATTRS:
                    out[f"{full}@{k}"] = v
        f.visititems(visit)
    return out


def same(a, b):
    """The names that differ between two dem.h5 files (missing on either side included)."""
    da, db = datasets(a), datasets(b)
    diff = sorted(set(da) ^ set(db))
    for k in sorted(set(da) & set(db)):
        x, y = np.asarray(da[k]), np.asarray(db[k])
        if x.shape != y.shape or x.dtype != y.dtype:
            diff.append(k)
        elif x.dtype.kind in "fc":  # bit for bit: the bytes, so that NaNs and signed zeros count too
            if x.tobytes() != y.tobytes():
                diff.append(k)
        elif not np.array_equal(x, y):
            diff.append(k)
    return diff


def short_scenes(names, tmp):
    sys.path.insert(0, str(ROOT / "tests" / "robustness"))
    from shipped_scenes import short_variant  # the variants the robustness suite runs

    out = []
    for p in names:
        p = pathlib.Path(p)
        scene = short_variant(json.loads(p.read_text()), p)
        dst = pathlib.Path(tmp) / f"{p.stem}.json"
        dst.write_text(json.dumps(scene))
        out.append(dst)
    return out


def liggghts_beds(shared, tmp):
    """The LIGGGHTS comparison's beds (bench/dem/liggghts_compare.py), shortened: (settle, timed) steps."""
    sys.path.insert(0, str(ROOT / "bench" / "dem"))
    from liggghts_compare import needle_scene

    runs = str(pathlib.Path(shared) / "runs")
    out = []
    for stem, n, aspect, steps in (("liggghts-N2000", 2000, None, (3000, 1000)), ("liggghts-N8000", 8000, None, (1000, 500)),
                                   ("liggghts-needles-AR10", 2000, 10, (3000, 500))):
        scene = needle_scene(runs, n, "", *steps, aspect=aspect)
        scene.pop("output")
        scene["output"] = {"series_every": 100}
        dst = pathlib.Path(tmp) / f"{stem}.json"
        dst.write_text(json.dumps(scene))
        out.append(dst)
    return out


def coverage(path):
    """What the run exercised: its steps and, with breakage, its breaks."""
    with h5py.File(path, "r") as f:
        steps = int(f["series/step"][-1])
        breaks = f"{len(f['events/time'])} breaks" if "events" in f else "no breakage"
    return f"{steps} steps, {breaks}"


def run(build, scene, threads, out):
    cmd = [str(pathlib.Path(build) / "dem" / "needle-dem"), "run", str(scene), "-o", str(out), "-t", str(threads),
           "--no-frames", "-q"]
    subprocess.run(cmd, check=True)
    return pathlib.Path(out) / "dem.h5"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--reference", help="the build before the change")
    ap.add_argument("--scenes", nargs="*", default=None, help="scene files (default: data/scenes/*.json)")
    ap.add_argument("--threads", nargs="*", type=int, default=[1, 2])
    ap.add_argument("--compare", nargs=2, metavar="DEM_H5")
    ap.add_argument("--liggghts-beds", metavar="SHARED_LIGGGHTS", help="also the LIGGGHTS beds (../shared/bench/liggghts)")
    ap.add_argument("--ignore", nargs="*", default=[], metavar="DATASET",
                    help="datasets a change is meant to move and the trajectory does not depend on (e.g. /series/neighbor_skin)")
    args = ap.parse_args()
    SKIP_DATASETS.update(args.ignore)
    if args.compare:
        diff = same(*args.compare)
        print("same bits" if not diff else "differ: " + ", ".join(diff))
        return 1 if diff else 0
    if not args.reference:
        ap.error("give --reference BUILD (or --compare A B)")
    names = args.scenes if args.scenes else sorted(str(p) for p in (ROOT / "data" / "scenes").glob("*.json"))
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        scenes = [] if args.scenes == [] else short_scenes(names, tmp)
        if args.liggghts_beds:
            scenes += liggghts_beds(args.liggghts_beds, tmp)
        for scene in scenes:
            for t in args.threads:
                a = run(args.reference, scene, t, pathlib.Path(tmp) / f"ref-{scene.stem}-{t}")
                b = run(args.build, scene, t, pathlib.Path(tmp) / f"new-{scene.stem}-{t}")
                diff = same(a, b)
                failed += bool(diff)
                print(f"{scene.stem}, {t} thread(s), {coverage(a)}: " + ("same bits" if not diff else "DIFFER: " + ", ".join(diff[:8])))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
