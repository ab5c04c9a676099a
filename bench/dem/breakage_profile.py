#!/usr/bin/env python3
"""Where a step of the agitated needle bed goes, with and without breakage: perf samples per
closest-point search (`capsuleGeometry`), so that builds and variants compare on a host whose
speed drifts (issue 4's whole-step target). The search's work per step is the same in `off` and
`unbreakable` (one trajectory); `on`'s daughters are shorter and hold fewer pairs per particle,
so per search its costs look larger: the last column normalises by the integration instead
(per particle-step, the benchmark's measure).

Runs the three variants of breakage_overhead.py (off, unbreakable, on) to a checkpoint at
--at steps, then each from its checkpoint to the end under `perf record`, and prints, per
variant, the samples per search of the pair kernel, the contact law, breakage's own functions
and the rest. Needs perf (Debian: linux-perf) and python3-h5py.

Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/breakage_profile.py --build build [--work /tmp/breakage-profile]
      [--at 32021] [--binary OTHER_NEEDLE_DEM ...] [--test-every K ...] [--out bench/results/dem-breakage-profile.md]
The checkpoints are kept in --work and reused; --binary profiles other builds of needle-dem
from the same checkpoints (same checkpoint format), one after another. --test-every K adds the
`unbreakable` and `on` variants with break tests every K steps (breakage.test_every).
"""
import argparse
import collections
import datetime
import hashlib
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from breakage_overhead import variant  # noqa: E402

KINDS = ("off", "unbreakable", "on")
BREAKAGE = ("mayBreak", "strongestPlane", "contactsOf", "summarise", "afterForces", "addContact", "sideFrame",
            "indexWallContacts", "gatherContacts", "applyBreaks")


def group(symbol):
    if "capsuleGeometry" in symbol:
        return "search"
    if "capsuleKernel" in symbol or "capsuleBatch" in symbol or "sphereKernel" in symbol:
        return "kernel"
    if "capsuleLaw" in symbol or "sphereLaw" in symbol:
        return "law"
    if any(b in symbol for b in BREAKAGE):
        return "breakage"
    if "NeighborList::" in symbol:
        return "neighbour"
    if any(f in symbol for f in ("Simulation::firstHalf", "Simulation::secondHalf", "Particles::setOrientation",
                                 "firstHalfStep", "secondHalfStep", "Particles::turn")):
        return "integration"
    return "rest"


def checkpoint(build, scene_path, kind, at, work):
    """Runs `kind` until its checkpoint at step `at` is written; keeps it as ck-KIND-HASH.bin
    (HASH: of the scene, which a restart must match)."""
    digest = hashlib.sha256(open(scene_path, "rb").read()).hexdigest()[:12]
    target = os.path.join(work, f"ck-{kind}-{digest}.bin")
    if os.path.exists(target):
        return target
    out = os.path.join(work, f"to-ck-{kind}")
    shutil.rmtree(out, ignore_errors=True)
    ck = os.path.join(out, "checkpoint.bin")
    proc = subprocess.Popen([os.path.join(build, "dem", "needle-dem"), "run", scene_path, "-o", out, "-t", "1", "--no-frames"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # The checkpoint is written atomically (renamed into place): its appearance means complete.
    while not os.path.exists(ck):
        if proc.poll() is not None:
            raise SystemExit(f"{kind}: the run ended before step {at} (exit {proc.returncode})")
        time.sleep(0.5)
    shutil.copyfile(ck, target)
    proc.send_signal(signal.SIGKILL)  # (SIGTERM would write another checkpoint)
    proc.wait()
    return target


def profile(binary, scene_path, ck, work, tag):
    data = os.path.join(work, f"perf-{tag}.data")
    out = os.path.join(work, f"out-{tag}")
    cmd = ["perf", "record", "-q", "-F", "2000", "-o", data, binary, "run", scene_path, "--restart", ck, "-o", out,
           "-t", "1", "--no-frames"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    report = subprocess.run(["perf", "report", "-i", data, "--no-children", "--stdio", "-F", "sample,sym",
                             "--percent-limit", "0"], check=True, capture_output=True, text=True).stdout
    samples = collections.Counter()
    for line in report.splitlines():
        parts = line.split(None, 2)
        if line.startswith("#") or len(parts) < 3 or not parts[0].isdigit():
            continue
        samples[group(parts[2])] += int(parts[0])
    return samples


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--scene", default="data/scenes/agitation-cell-small.json")
    ap.add_argument("--work", default="/tmp/breakage-profile")
    ap.add_argument("--at", type=int, default=32021, help="checkpoint step (the benchmark's measured phase starts at 31021)")
    ap.add_argument("--binary", action="append", default=[], help="another needle-dem to profile from the same checkpoints")
    ap.add_argument("--test-every", type=int, action="append", default=[],
                    help="also profile unbreakable and on with break tests every K steps")
    ap.add_argument("--out", default="bench/results/dem-breakage-profile.md")
    a = ap.parse_args()
    if shutil.which("perf") is None:
        raise SystemExit("perf not found (Debian: apt-get install linux-perf)")
    os.makedirs(a.work, exist_ok=True)
    scene = json.load(open(a.scene))
    # Relative paths in the scene (the STL) resolve against the scene's folder.
    for w in scene["walls"]:
        if w.get("type") == "mesh":
            w["stl"] = os.path.abspath(os.path.join(os.path.dirname(a.scene), w["stl"]))
    binaries = [os.path.join(a.build, "dem", "needle-dem")] + a.binary
    command = " ".join(["/usr/bin/python3", "bench/dem/breakage_profile.py"] + sys.argv[1:])
    lines = ["# Where a step of the agitated needle bed goes: perf samples per closest-point search", "",
             f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores, one thread; scene {a.scene}, "
             f"each variant restarted from its checkpoint at step {a.at} to the end.", f"Command: `{command}`", "",
             "| binary | variant | kernel | law | breakage | neighbour | rest | all | all per integration |",
             "|---|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    shipped = scene.get("breakage", {}).get("test_every", 1)
    runs = [(kind, shipped) for kind in KINDS] + [(kind, k) for k in a.test_every if k != shipped for kind in KINDS[1:]]
    for kind, every in runs:
        s = variant(scene, kind, 0.5)
        s["output"]["checkpoint_every"] = a.at
        name = kind if every == shipped else f"{kind}-every{every}"
        if kind != "off":
            s["breakage"] = dict(s.get("breakage", {}), test_every=every)
        path = os.path.join(a.work, f"{name}.json")
        json.dump(s, open(path, "w"), indent=1)
        ck = checkpoint(a.build, path, name, a.at, a.work)
        for n, binary in enumerate(binaries):
            c = profile(binary, path, ck, a.work, f"{name}-{n}")
            per = {k: c[k] / c["search"] for k in c} if c["search"] else {}
            rest = per.get("rest", 0) + per.get("integration", 0)
            row = " | ".join(f"{per.get(k, 0):.2f}" for k in ("kernel", "law", "breakage", "neighbour")) + f" | {rest:.2f}"
            total = sum(c.values())
            label = kind if kind == "off" else f"{kind}, tested every {every} step{'s' if every > 1 else ''}"
            lines.append(f"| {binary} | {label} | {row} | {total / c['search']:.2f} | {total / c['integration']:.2f} |")
            print(lines[-1], flush=True)
    lines += ["", "kernel: the pair kernels (contact slots, sums, records); law: the batched contact laws; breakage: the "
              "break test's own functions (first bound, listing, sweeps, wall records, splitting); neighbour: the "
              "list's builds and checks; rest: walls, integration and the rest; all per integration: all samples "
              "over those of the integration (per particle-step). `off`: breakage not named; "
              "`unbreakable`: named, strength 1e30 Pa; `on`: as shipped (breaks: its trajectory is its own). "
              f"Break tests every k steps (breakage.test_every; the scene ships {shipped}): the contacts are "
              "recorded and the particles tested on those steps only.", ""]
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    open(a.out, "w").write("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
