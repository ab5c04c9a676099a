#!/usr/bin/env python3
"""needle-dem against LIGGGHTS 3.8 on the shared sphere bed (../shared/bench/liggghts), in the
same run: identical initial state (the shared CSVs), contact law, time step, walls and step
counts. Reports particle-steps per second per core of the timed phase as a ratio, and physics
parity of the settled bed (mean centre height within 1 %, coordination number within 5 %).
Then the same bed made of AR 10 needles, alternating with the bed as spheres over
--needle-rounds rounds: cost per particle-step relative to spheres (`--ns ''`: these beds only).

Needs the Debian packages liggghts, python3-h5py and time. Usage (from the repository root, built):
  /usr/bin/python3 bench/dem/liggghts_compare.py --build build --shared ../shared [--ns 2000,8000,32000] [--threads 1,2]
      [--rounds 3] [--needles 2000] [--needle-rounds 3] [--cpu N] [--out bench/results/dem-vs-liggghts.md]
One-thread and one-process runs of both codes are pinned to one CPU (--cpu; -1: not pinned).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np


def run_rss(cmd, cwd=None, env=None):
    """Runs cmd to the end; returns its peak resident memory in bytes (of the process started:
    for mpirun that is the launcher, so only serial runs are reported). Measured by GNU time
    (Debian package `time`) around the command: the rusage of a child of this script counts the
    script's own pages, which the child holds between fork and exec (both codes showed the
    script's 44 MiB)."""
    if not os.path.exists("/usr/bin/time"):
        sys.exit("liggghts_compare.py: /usr/bin/time not found (install the Debian package `time`)")
    with tempfile.NamedTemporaryFile(mode="r") as out:
        subprocess.run(["/usr/bin/time", "-f", "%M", "-o", out.name] + list(cmd), cwd=cwd, env=env, check=True)
        return int(out.read().split()[-1]) * 1024  # GNU time reports KiB


def pinned(cmd, cpu):
    """cmd pinned to `cpu` with taskset (None: as it is). Serial runs of both codes are pinned to
    the same CPU: on 2026-12-17 this VM's two vCPUs ran the same single-thread run 1.4x apart
    (1.42 s on CPU 0, 1.02 s on CPU 1, each alone), so an unpinned serial run's speed depended on
    where the scheduler put it, and so did the ratio."""
    return cmd if cpu is None else ["taskset", "-c", str(cpu)] + list(cmd)


def liggghts(workdir, n, procs, nsettle, ntimed, cpu=None):
    tag = f"N{n}_np{procs}"
    cmd = ["liggghts", "-in", "in.bench", "-var", "data", f"runs/init_N{n}.data", "-var", "out", f"runs/{tag}",
           "-var", "nsettle", str(nsettle), "-var", "ntimed", str(ntimed), "-var", "nrep", "1",
           "-log", f"log.{tag}", "-screen", "none"]
    if procs > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(procs)] + cmd
    else:
        cmd = pinned(cmd, cpu)
    rss = run_rss(cmd, cwd=workdir)
    log = open(os.path.join(workdir, f"log.{tag}")).read()
    loops = [float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+) on", log)]
    # The log echoes the print command before its output: take the line with numbers.
    settled = re.findall(r"SETTLED step=\d+ ke_trans=\S+ ke_rot=\S+ zmax=(\S+) zmean=(\S+) Zpp=(\S+) pairs=(\S+)", log)[-1]
    # loops: settle, run 0, timed, run 0
    return {"settle_s": loops[0], "timed_s": loops[2], "zmean": float(settled[1]), "Z": float(settled[2]),
            "rss": rss, "command": " ".join(cmd)}


def needle_scene(shared_runs, n, out, nsettle, ntimed, aspect=None):
    meta = json.load(open(os.path.join(shared_runs, f"scene_N{n}.json")))
    box, mat = dict(meta["box"]), meta["material"]
    r = mat["radius"]
    if aspect is not None:
        # The needle-cost beds: N particles of the same radius and material, as spheres (AR 1) or
        # AR 10 needles, in one wider box (3 x 3 of the shared bed's footprint: a 20 mm needle
        # does not fit the 20 mm box lying down) and poured from a region 10 % full of solid,
        # so both settle into a bed within the settling steps.
        box["xhi"], box["yhi"] = 3 * box["xhi"], 3 * box["yhi"]
        volume = n * (4.0 / 3.0 * np.pi * r**3 + np.pi * r**2 * 2 * r * (aspect - 1))
        region_h = volume / (0.1 * (box["xhi"] - 2 * r) * (box["yhi"] - 2 * r)) + 2 * r * aspect
        box["zhi"] = region_h + 2 * r
    walls = []
    for axis, (lo, hi) in enumerate([(box["xlo"], box["xhi"]), (box["ylo"], box["yhi"]), (box["zlo"], box["zhi"])]):
        for side, pos in ((1, lo), (-1, hi)):
            point, normal = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            point[axis], normal[axis] = pos, float(side)
            walls.append({"name": f"{'xyz'[axis]}{0 if side > 0 else 1}", "type": "plane", "material": "glass",
                          "point": point, "normal": normal})
    if aspect is None:
        particles = [{"material": "glass", "csv": os.path.abspath(os.path.join(shared_runs, f"init_N{n}.csv"))}]
    else:
        # The region keeps a radius off the walls: insertion places no particle overlapping one.
        particles = [{"material": "glass", "count": n, "radius": r, "aspect_ratio": aspect,
                      "region": {"box": {"min": [box["xlo"] + r, box["ylo"] + r, box["zlo"] + r],
                                         "max": [box["xhi"] - r, box["yhi"] - r, box["zhi"] - r]}}}]
    return {
        "description": f"The shared LIGGGHTS sphere bed, N = {n}" + (f", as AR {aspect} needles" if aspect else ""),
        "seed": 12345,
        "materials": [{"name": "glass", "density": mat["density"], "young": mat["youngs_modulus"], "poisson": mat["poisson"]}],
        "interactions": [{"between": ["glass", "glass"], "friction": mat["friction"], "restitution": mat["restitution"]}],
        "particles": particles,
        "walls": walls,
        "effects": ["gravity", "friction", "contact_damping"],
        "gravity": meta["gravity"],
        "time_step": {"value": meta["dt"]},
        # The shared bench's skin for the LIGGGHTS comparison; the needle-cost beds use needle-dem's
        # defaults (0.1 d for spheres, for capsules adaptive from 0.5 d: AdaptiveSkin), as a user would.
        **({"neighbor": {"skin": 0.0002}} if aspect is None else {}),
        "phases": [{"name": "settle", "steps": nsettle}, {"name": "timed", "steps": ntimed}],
        "output": {"folder": out, "series_every": 1000, "snapshot_every": nsettle, "progress_seconds": 60},
    }


def needle(build, scene_file, out, threads, cpu=None):
    cmd = [os.path.join(build, "dem", "needle-dem"), "run", scene_file, "--out", out, "--threads", str(threads), "--no-frames", "-q"]
    if threads == 1:
        cmd = pinned(cmd, cpu)
    rss = run_rss(cmd, env=dict(os.environ, OMP_NUM_THREADS=str(threads)))
    with h5py.File(os.path.join(out, "dem.h5")) as f:
        ph = f["phases"]
        settled = f["snapshots/snapshot_%09d/position" % int(ph["steps"][0])][...]
        series_step = f["series/step"][...]
        k = int(np.argmin(np.abs(series_step - ph["steps"][0])))
        n = settled.shape[0]
        return {"settle_s": float(ph["wall_seconds"][0]), "timed_s": float(ph["wall_seconds"][1]),
                "zmean": float(settled[:, 2].mean()), "Z": 2.0 * float(f["series/n_contacts"][k]) / n,
                "rss": rss, "held_per_particle": float(f["memory"].attrs["bytes_per_particle"]),
                "pairs_per_particle": float(f["memory"].attrs["pairs"]) / n, "command": " ".join(cmd)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--ns", default="2000,8000,32000", help="sphere beds against LIGGGHTS ('': none, the needle beds only)")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--nsettle", type=int, default=12500)
    ap.add_argument("--ntimed", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=1,
                    help="runs of each sphere bed by both codes, alternating; the table gives the median of the rounds' ratios")
    ap.add_argument("--needles", type=int, default=2000, help="N of the AR 10 needle bed (0: skip)")
    ap.add_argument("--needle-rounds", type=int, default=3,
                    help="runs of the AR 1 and AR 10 beds, alternating: the host's speed drifts between two runs")
    ap.add_argument("--out", default="bench/results/dem-vs-liggghts.md")
    ap.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)),
                    help="CPU for every one-thread and one-process run of both codes (taskset); -1: not pinned. "
                         "Default: the highest-numbered CPU this script may use")
    args = ap.parse_args()
    cpu = None if args.cpu < 0 else args.cpu
    if cpu is not None and not shutil.which("taskset"):
        sys.exit("liggghts_compare.py: taskset not found (Debian package util-linux), or pass --cpu -1")
    src = os.path.join(args.shared, "bench", "liggghts")
    work = tempfile.mkdtemp(prefix="needle-liggghts-")
    for f in ("in.bench", "gen_init.py"):
        shutil.copy(os.path.join(src, f), work)
    os.makedirs(os.path.join(work, "runs"))
    rows = []
    for n in [int(x) for x in args.ns.split(",") if x]:
        subprocess.run([sys.executable, "gen_init.py", "-n", str(n), "-o", "runs"], cwd=work, check=True,
                       stdout=subprocess.DEVNULL)
        scene = needle_scene(os.path.join(src, "runs"), n, os.path.join(work, f"needle_N{n}"), args.nsettle, args.ntimed)
        scene_file = os.path.join(work, f"scene_N{n}.json")
        json.dump(scene, open(scene_file, "w"), indent=1)
        for p in [int(x) for x in args.threads.split(",")]:
            # Each round runs LIGGGHTS, then needle-dem, and gives its own ratio: the host's speed
            # drifts (by 1.4x within a run of this script, 2026-12-17), and the median of the rounds'
            # ratios is less at its mercy than one pair of runs.
            rounds = []
            for k in range(args.rounds):
                lig = liggghts(work, n, p, args.nsettle, args.ntimed, cpu)
                ours = needle(args.build, scene_file, os.path.join(work, f"needle_N{n}_t{p}_{k}"), p, cpu)
                rate = lambda r: n * args.ntimed / r["timed_s"] / p
                rounds.append((lig, ours, rate(lig), rate(ours)))
                print(f"N {n} x{p} round {k + 1}: LIGGGHTS {rate(lig):.3e}, needle-dem {rate(ours):.3e} p-steps/s/core, ratio "
                      f"{rate(ours)/rate(lig):.2f}; zmean {lig['zmean']:.6f} vs {ours['zmean']:.6f}, Z {lig['Z']:.3f} vs {ours['Z']:.3f}",
                      flush=True)
            rows.append((n, p, rounds))
    needle_rows = []
    if args.needles:
        n = args.needles
        scene_files = {}
        for aspect in (1, 10):
            scene_files[aspect] = os.path.join(work, f"scene_needles_AR{aspect}.json")
            json.dump(needle_scene(os.path.join(src, "runs"), n, "", args.nsettle, args.ntimed, aspect=aspect),
                      open(scene_files[aspect], "w"), indent=1)
        # The two beds alternate, round after round, and each round gives its own ratio: run once
        # each, minutes apart, the ratio moved between 2.3 and 3.8 with an unchanged rod path.
        for k in range(args.needle_rounds):
            row = []
            for aspect in (1, 10):
                r = needle(args.build, scene_files[aspect], os.path.join(work, f"needles_AR{aspect}_{k}"), 1, cpu)
                row.append((aspect, r, n * args.ntimed / r["timed_s"]))
                print(f"round {k + 1}, AR {aspect}: {n * args.ntimed / r['timed_s']:.3e} p-steps/s, Z {r['Z']:.2f}", flush=True)
            needle_rows.append(row)
    model = re.search(r"model name\s*:\s*(.*)", open("/proc/cpuinfo").read()).group(1)
    pin = f"--cpu {args.cpu}" if cpu is not None else "--cpu -1"
    with open(args.out, "w") as f:
        ns = args.ns if args.ns else "''"
        f.write("# needle-dem against LIGGGHTS 3.8 on the shared sphere bed\n\n" if rows else "# needle-dem: the cost of AR 10 needles against spheres\n\n")
        f.write(f"Produced by `/usr/bin/python3 bench/dem/liggghts_compare.py --ns {ns} --threads {args.threads} --rounds {args.rounds} "
                f"--needles {args.needles} "
                f"--needle-rounds {args.needle_rounds} {pin}` on {time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores ({model})."
                + (f" Every one-thread and one-process run of both codes was pinned to CPU {cpu} (taskset)." if cpu is not None else ""))
        if rows:
            f.write(f" Both codes ran in the same invocation, one after the other, on identical initial states (the shared CSVs), "
                    f"{args.nsettle} settling steps and {args.ntimed} timed steps, {args.rounds} round(s) of LIGGGHTS then needle-dem "
                    "for each bed. The host varies by up to 30 % between runs (../shared/bench/liggghts/README.md), more on some "
                    "days: the ratio is the median of the rounds' ratios, the rates those of the round nearest it.\n\n")
            f.write("| N | processes / threads | LIGGGHTS p-steps/s/core | needle-dem p-steps/s/core | ratio | rounds' ratios | "
                    "settled mean z: LIGGGHTS, needle-dem (diff) | Z: LIGGGHTS, needle-dem (diff) |\n")
            f.write("|---|---|---|---|---|---|---|---|\n")
        else:
            f.write(f" {args.nsettle} settling and {args.ntimed} timed steps per bed.\n")
        for n, p, rounds in rows:
            ratios = [ro / rl for _, _, rl, ro in rounds]
            median = float(np.median(ratios))
            lig, ours, rl, ro = rounds[int(np.argmin([abs(x - median) for x in ratios]))]  # the round nearest the median
            f.write(f"| {n} | {p} | {rl:.3e} | {ro:.3e} | **{median:.2f}** | {', '.join(f'{x:.2f}' for x in ratios)} | "
                    f"{lig['zmean'] * 1e3:.4f} mm, {ours['zmean'] * 1e3:.4f} mm "
                    f"({100 * (ours['zmean'] / lig['zmean'] - 1):+.2f} %) | {lig['Z']:.3f}, {ours['Z']:.3f} ({100 * (ours['Z'] / lig['Z'] - 1):+.1f} %) |\n")
        serial = [(n, rounds[0][0], rounds[0][1]) for n, p, rounds in rows if p == 1]
        if serial:
            f.write("\n## Memory (serial runs)\n\n| N | LIGGGHTS peak RSS | needle-dem peak RSS | needle-dem held per particle "
                    "(particles + neighbour list + pair kernel + wall histories, /memory) | pairs in the list per particle |\n|---|---|---|---|---|\n")
            for n, lig, ours in serial:
                f.write(f"| {n} | {lig['rss'] / 2**20:.1f} MiB | {ours['rss'] / 2**20:.1f} MiB | {ours['held_per_particle']:.0f} B | "
                        f"{ours['pairs_per_particle']:.2f} |\n")
            if len(serial) > 1:
                (n0, l0, o0), (n1, l1, o1) = serial[0], serial[-1]
                f.write(f"\nPeak RSS per added particle between N = {n0} and {n1}: LIGGGHTS "
                        f"{(l1['rss'] - l0['rss']) / (n1 - n0):.0f} B, needle-dem {(o1['rss'] - o0['rss']) / (n1 - n0):.0f} B.\n")
        if needle_rows:
            f.write(f"\n## Needles: N = {args.needles} spheres (AR 1) and AR 10 spherocylinders of the same radius and material "
                    "(poured at random from a region 10 % full into a box of 3 x 3 times the shared footprint, settled, then timed), one thread, "
                    f"needle-dem's default skins; {len(needle_rows)} rounds, AR 1 then AR 10 in each\n\n"
                    "| round | AR 1 p-steps/s | AR 10 p-steps/s | cost per particle-step relative to spheres |\n|---|---|---|---|\n")
            ratios = []
            for k, ((_, _, r1), (_, _, r10)) in enumerate(needle_rows):
                ratios.append(r1 / r10)
                f.write(f"| {k + 1} | {r1:.3e} | {r10:.3e} | {r1 / r10:.2f} |\n")
            f.write(f"\nMedian of the rounds: **{float(np.median(ratios)):.2f}**.\n\n"
                    "| aspect ratio | Z | held per particle | pairs per particle |\n|---|---|---|---|\n")
            for aspect, r, _ in needle_rows[-1]:
                f.write(f"| {aspect} | {r['Z']:.2f} | {r['held_per_particle']:.0f} B | {r['pairs_per_particle']:.2f} |\n")
        f.write("\nCommands, as run:\n\n")
        for n, p, rounds in rows:
            for lig, ours, _, _ in rounds:
                f.write(f"    {lig['command']}\n    {ours['command']}\n")
        for row in needle_rows:
            for _, r, _ in row:
                f.write(f"    {r['command']}\n")
    print("wrote", args.out)


if __name__ == "__main__":
    main()
