#!/usr/bin/env python3
"""What breakage bookkeeping costs per step of an agitated needle bed (issue target: <= 15 %).

Runs one agitation-cell scene three ways, in the same run, on the same machine:
  off     the scene without the breakage effect (no loads, no contact recording);
  unbreakable  breakage named and on, strength 1e30 Pa: every plane's loads are evaluated each
          step but nothing breaks, so the trajectory is the one of `off` and the wall-time
          difference is the bookkeeping alone;
  on      the scene as shipped: particles break (the count grows, so compare per particle-step).
The agitation is shortened (agitate, then a breakage phase of --revolutions) to keep it quick.
Reports the breakage phase's particle-steps per second, the ratio to `off`, the breakage timer
and the planes evaluated per particle-step.

Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/breakage_overhead.py --build build [--scene data/scenes/agitation-cell-small.json]
      [--revolutions 0.5] [--threads 1] [--test-every K] [--side-by-side] [--out bench/results/dem-breakage-overhead.md]
--test-every replaces the scene's breakage.test_every. Each breakage run also times its steps that
tested for breaks apart from the others (dem.h5 /timings, break_tests_added): that ratio is taken
within one run, so the host's drift slows both kinds of step alike.
With --side-by-side, unbreakable and on are also each run at the same time as off, one per core,
then with the cores swapped: the steadier whole-run ratio on a host whose speed drifts.
"""
import argparse
import copy
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile

import h5py


def variant(scene, kind, revolutions):
    s = copy.deepcopy(scene)
    phases = s["phases"]
    # Keep fill and compress; a short agitation to steady the flow, then the measured phase.
    agit = next(i for i, p in enumerate(phases) if "walls" in p and any("rotate" in w for w in p["walls"].values()))
    s["phases"] = phases[:agit] + [dict(phases[agit], until={"revolutions": 0.25, "max_time": 100}),
                                   {"name": "measure", "until": {"revolutions": 0.25 + revolutions, "max_time": 100},
                                    "check_every": 50, "breakage": kind != "off"}]
    if kind == "off":
        s["effects"] = [e for e in s["effects"] if e != "breakage"]
        s.pop("breakage", None)
        for p in s["phases"]:
            p.pop("breakage", None)
    if kind == "unbreakable":
        for m in s["materials"]:
            if "tensile_strength" in m:
                m["tensile_strength"] = 1e30
                m.pop("shear_strength", None)
    s["output"] = dict(s["output"], folder="run", frames_every=0, snapshot_every=0)
    return s


def start(build, scene_path, scene, kind, revolutions, threads, work, tag="", cpu=None):
    """Starts one variant (pinned to `cpu` with taskset if given); finish() waits and reads it."""
    path = os.path.join(work, f"{kind}.json")
    json.dump(variant(scene, kind, revolutions), open(path, "w"), indent=1)
    # Relative paths in the scene (the STL) resolve against the scene's folder: copy the mesh.
    for w in scene["walls"]:
        if w.get("type") == "mesh":
            src = os.path.normpath(os.path.join(os.path.dirname(scene_path), w["stl"]))
            dst = os.path.normpath(os.path.join(work, w["stl"]))
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            if not os.path.exists(dst):
                open(dst, "wb").write(open(src, "rb").read())
    out = os.path.join(work, f"out-{kind}{tag}")
    cmd = [os.path.join(build, "dem", "needle-dem"), "run", path, "-o", out, "-t", str(threads), "--no-frames"]
    pinned = ["taskset", "-c", str(cpu)] + cmd if cpu is not None else cmd
    return kind, out, cmd, subprocess.Popen(pinned, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def finish(started):
    kind, out, cmd, proc = started
    if proc.wait() != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {proc.returncode})")
    with h5py.File(os.path.join(out, "dem.h5")) as f:
        ph = f["phases"]
        k = list(ph["name"][:]).index(b"measure") if isinstance(ph["name"][0], bytes) else list(ph["name"][:]).index("measure")
        t = f["timings"].attrs
        events = len(f["events/time"]) if "events" in f else 0
        swept = float(f["events"].attrs["planes_swept"] / f["events"].attrs["planes_evaluated"]) if "events" in f else 0.0
        listed = float(f["events"].attrs["contacts_listed"] / f["events"].attrs["particle_steps_tested"]) if "events" in f else 0.0
        tested, untested = int(t.get("break_tested_steps", 0)), int(t.get("break_untested_steps", 0))
        within = {"added": float(t["break_tests_added"]), "tested_ms": 1e3 * float(t["break_tested_steps_seconds"]) / tested,
                  "untested_ms": 1e3 * float(t["break_untested_steps_seconds"]) / untested} if tested and untested else None
        return {"within": within, "kind": kind, "steps": int(ph["steps"][k]), "wall": float(ph["wall_seconds"][k]),
                "psps": float(ph["particle_steps_per_second"][k]), "breakage_s": float(t["breakage"]),
                "pair_s": float(t["pair"]), "events": events,
                "n_end": int(f["series/n_particles"][-1]), "swept": swept, "listed": listed, "command": " ".join(cmd),
                "out": out}


def write_report(text, path):
    """Prints a study's markdown report and writes it to `path` (its folder made if missing)."""
    print(text)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    open(path, "w").write(text)


def run(*args, **kw):
    return finish(start(*args, **kw))


def side_by_side(a, scene, work):
    """Each variant against `off` at the same time, one per core, then with the cores swapped:
    the host's drift (up to 50 % within an hour here) then slows both runs of a pair alike.
    Returns per variant the cost per particle-step over off's, one per pair of runs."""
    ratios = {"unbreakable": [], "on": []}
    for kind in ratios:
        for n, (c_kind, c_off) in enumerate(((0, 1), (1, 0))):
            pk = start(a.build, a.scene, scene, kind, a.revolutions, 1, work, f"-sbs{n}", c_kind)
            po = start(a.build, a.scene, scene, "off", a.revolutions, 1, work, f"-sbs{kind}{n}", c_off)
            rk, ro = finish(pk), finish(po)
            ratios[kind].append((ro["psps"] / rk["psps"], c_kind, rk, ro))
    return ratios


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--scene", default="data/scenes/agitation-cell-small.json")
    ap.add_argument("--revolutions", type=float, default=0.5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="bench/results/dem-breakage-overhead.md")
    ap.add_argument("--test-every", type=int, help="break tests every K steps (default: the scene's breakage.test_every)")
    ap.add_argument("--side-by-side", action="store_true",
                    help="also run unbreakable and on each against off at the same time, one per core, cores swapped "
                         "(one thread each; needs 2 cores)")
    a = ap.parse_args()
    if a.side_by_side and (a.threads != 1 or (os.cpu_count() or 1) < 2):
        ap.error("--side-by-side runs two one-thread runs at once: it needs --threads 1 and at least 2 cores")
    scene = json.load(open(a.scene))
    if a.test_every is not None:
        scene["breakage"] = dict(scene.get("breakage", {}), test_every=a.test_every)
    with tempfile.TemporaryDirectory() as work:
        rows = [run(a.build, a.scene, scene, k, a.revolutions, a.threads, work) for k in ("off", "unbreakable", "on")]
        # Planes per particle: the shipped spacing on the initial needles (the bench's own count).
        with h5py.File(os.path.join(work, "out-unbreakable", "dem.h5")) as f:
            e = f["events"].attrs
            planes = e["planes_evaluated"] / e["particle_steps_tested"]
            swept = e["planes_swept"] / e["planes_evaluated"]
        pairs = side_by_side(a, scene, work) if a.side_by_side else None
    off = rows[0]
    lines = ["# Breakage bookkeeping cost on an agitated needle bed",
             "",
             f"{datetime.date.today()}, {platform.node()}, {os.cpu_count()} cores, {a.threads} thread(s); "
             f"scene {a.scene}, measured phase {a.revolutions} revolution(s) after 0.25 to steady.",
             f"Command: `/usr/bin/python3 bench/dem/breakage_overhead.py --build {a.build} --scene {a.scene} "
             f"--revolutions {a.revolutions} --threads {a.threads}"
             f"{f' --test-every {a.test_every}' if a.test_every is not None else ''}{' --side-by-side' if a.side_by_side else ''}`",
             "",
             f"Break tests every {scene.get('breakage', {}).get('test_every', 1)} step(s) (breakage.test_every; "
             "bench/results/dem-breakage-test-interval.md). "
             f"Planes per particle and tested step (unbreakable run): {planes:.3g}; share whose loads were formed "
             f"(the rest ruled out by the stress bounds): {swept:.3g}",
             "",
             "| run | steps | wall s | particle-steps/s | cost per particle-step / off | breakage timer s | "
             "breakage timer / rest of the phase | tests add, within the run (tested / untested step, ms) | "
             "contacts listed | planes swept | events | particles at end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        w = r["within"]
        within = f"{w['added']:.3f} ({w['tested_ms']:.3g} / {w['untested_ms']:.3g})" if w else "-"
        lines.append(f"| {r['kind']} | {r['steps']} | {r['wall']:.2f} | {r['psps']:.3g} | {off['psps'] / r['psps']:.3f} | "
                     f"{r['breakage_s']:.2f} | {r['breakage_s'] / (r['wall'] - r['breakage_s']):.3f} | {within} | {r['listed']:.3f} | "
                     f"{r['swept']:.2e} | {r['events']} | {r['n_end']} |")
    lines += ["", "`off`: breakage not named. `unbreakable`: named, strength 1e30 Pa (same trajectory as off; the "
              "difference is the bookkeeping: contact recording, internal loads, break test). `on`: as shipped.",
              "The host's speed drifts by 15-30 % between runs, so the ratio of the breakage timer to the rest of the "
              "same run's phase is the steadier measure of the bookkeeping's cost; `cost per particle-step / off` holds all "
              "of it (the pair kernel's recording too). `tests add, within the run`: the run's mean step over its mean "
              "step without a break test, less 1 (dem.h5 /timings, break_tests_added): immune to the drift, but blind to "
              "any cost breakage adds to the untested steps (none found: a never-tested run's perf samples were 1.004x "
              "off's, bench/results/dem-breakage-profile.md). Each particle is tested in up to three "
              "stages: a bound from the sums the force kernels form by segments of its planes (all particles, one "
              "vectorised loop), then, where "
              "that does not settle it, its contacts are listed (`contacts listed`: the share of particle-steps) and "
              "bounded one by one, then the loads at every plane (`planes swept`: the share of planes whose loads were "
              "formed).", ""]
    if pairs:
        lines += ["Side by side: each variant and `off` at the same time, one per core (taskset), then with the cores "
                  "swapped, so that the host's drift slows both runs of a pair alike.", "",
                  "| run | its core | cost per particle-step / off (same time) | breakage timer / rest of the phase | "
                  "tests add, within the run | pair s (off's) | events |", "|---|---|---|---|---|---|---|"]
        for kind, runs in pairs.items():
            for ratio, cpu, rk, ro in runs:
                within = f"{rk['within']['added']:.3f}" if rk["within"] else "-"
                lines.append(f"| {kind} | {cpu} | {ratio:.3f} | {rk['breakage_s'] / (rk['wall'] - rk['breakage_s']):.3f} | "
                             f"{within} | {rk['pair_s']:.2f} ({ro['pair_s']:.2f}) | {rk['events']} |")
            g = (runs[0][0] * runs[1][0]) ** 0.5
            lines.append(f"| {kind}, both | | **{g:.3f}** (geometric mean) | | | | |")
        lines.append("")
    write_report("\n".join(lines), a.out)


if __name__ == "__main__":
    sys.exit(main())
