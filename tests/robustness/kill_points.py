#!/usr/bin/python3
"""kill -9 at many points of a short DEM run and of the other tools' writes: nothing
complete-looking remains, and a restart from the last checkpoint (or a rerun) gives the
uninterrupted result bit for bit.

The points are the runs' own commits (NEEDLE_FAULT_KILL_AT_COMMIT=N kills the program just
before its N-th output is renamed into place) and a few kills at seeded random times.

    kill_points.py --build BUILD [--points 20] [--timed 3]
"""
import argparse
import random
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

import robust
from robust import write_json

# Datasets that hold the wall clock or the machine, not the trajectory.
NOT_COMPARED = ("/timings", "/provenance", "/memory", "/phases/wall_seconds", "/phases/particle_steps_per_second")


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not any(("/" + name).startswith(p) for p in NOT_COMPARED):
                out["/" + name] = obj[()]
        f.visititems(visit)
    return out


def same_datasets(a, b):
    """Names of the datasets that differ between two HDF5 files (empty: the same bits)."""
    da, db = datasets(a), datasets(b)
    differ = sorted(set(da) ^ set(db))
    for k in set(da) & set(db):
        x, y = np.asarray(da[k]), np.asarray(db[k])
        if x.dtype == object or y.dtype == object:  # strings: compare the values, not the pointers
            if x.tolist() != y.tolist():
                differ.append(k)
        elif x.shape != y.shape or x.tobytes() != y.tobytes():
            differ.append(k)
    return differ


def compare_runs(ref, got):
    """Problems of a finished run folder against the uninterrupted one."""
    problems = [f"dem.h5 {k}" for k in same_datasets(ref / "dem.h5", got / "dem.h5")]
    for sub, pattern in (("frames", "*.vtp"), ("snapshots", "*.h5")):
        r = sorted(p.name for p in (ref / sub).glob(pattern))
        g = sorted(p.name for p in (got / sub).glob(pattern))
        if r != g:
            problems.append(f"{sub}/ holds {g}, the uninterrupted run {r}")
            continue
        for name in r:
            if sub == "frames" and (ref / sub / name).read_bytes() != (got / sub / name).read_bytes():
                problems.append(f"{sub}/{name} differs")
            if sub == "snapshots" and same_datasets(ref / sub / name, got / sub / name):
                problems.append(f"{sub}/{name} differs")
    if (ref / "frames.pvd").read_bytes() != (got / "frames.pvd").read_bytes():
        problems.append("frames.pvd differs")
    # /timings is whole across restarts: its step counts are the uninterrupted run's.
    with h5py.File(ref / "dem.h5", "r") as fr, h5py.File(got / "dem.h5", "r") as fg:
        for k in ("break_tested_steps", "break_untested_steps"):
            if fr["timings"].attrs[k] != fg["timings"].attrs[k]:
                problems.append(f"/timings {k}: {fg['timings'].attrs[k]}, uninterrupted {fr['timings'].attrs[k]}")
    return problems


def looks_incomplete(folder):
    """Problems if a killed run's folder looks finished: dem.h5 is written last, so a folder
    with dem.h5 holds a whole run (frames.pvd, written just before it, lists only frames that
    exist)."""
    problems = []
    if (folder / "dem.h5").exists():
        problems.append("dem.h5 exists after the kill")
    pvd = folder / "frames.pvd"
    if pvd.exists():
        import re
        for f in re.findall(r'file="([^"]+)"', pvd.read_text()):
            if not (folder / f).exists():
                problems.append(f"frames.pvd lists {f}, which does not exist")
    return problems


def dem(tools, cwd, out, extra=(), env=None):
    return robust.run([tools.dem, "run", "scene.json", "-o", out, "-q", "-t", "1"] + list(extra), cwd=cwd, env=env)


def resume(tools, cwd, out):
    """Finish a killed run: from its checkpoint if it has one, else from the start."""
    if (cwd / out / "checkpoint.bin").exists():
        return dem(tools, cwd, out, ["--restart", f"{out}/checkpoint.bin"])
    return dem(tools, cwd, out, ["--overwrite"])


def commits_of_a_run(tools, cwd, scene):
    """The uninterrupted run and the number of files it renames into place: its frames,
    snapshots and checkpoints, frames.pvd and dem.h5."""
    rc, out = dem(tools, cwd, "ref")
    assert rc == 0, out
    ref = cwd / "ref"
    with h5py.File(ref / "dem.h5", "r") as f:
        steps = int(f["series/step"][-1])
    checkpoints = steps // scene["output"]["checkpoint_every"]
    files = len(list((ref / "frames").glob("*.vtp"))) + len(list((ref / "snapshots").glob("*.h5")))
    return ref, files + checkpoints + 2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True)
    ap.add_argument("--points", type=int, default=20, help="commit points of the DEM run")
    ap.add_argument("--timed", type=int, default=3, help="kills at random times")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    tools = robust.Tools(a.build)
    fx = robust.Fixture(tools)
    failures, points = 0, 0
    try:
        base = fx.case_dir("kill")
        write_json(base / "scene.json", fx.scene)
        ref, commits = commits_of_a_run(tools, base, fx.scene)
        picks = sorted(set(np.linspace(1, commits, a.points).astype(int)))

        def report(label, problems):
            nonlocal failures, points
            points += 1
            print(("ok   " if not problems else "FAIL ") + label)
            for p in problems:
                print("     " + p)
            failures += bool(problems)

        for n in picks:
            out = f"k{n}"
            rc, text = dem(tools, base, out, env={"NEEDLE_FAULT_KILL_AT_COMMIT": str(n)})
            problems = []
            if rc == 0:  # the run made fewer commits than n
                problems += compare_runs(ref, base / out)
                report(f"dem: commit {n} (the run made fewer; it finished)", problems)
                continue
            if rc != -signal.SIGKILL:
                problems.append(f"exit {rc}, expected to be killed: {text[-300:]}")
            problems += looks_incomplete(base / out)
            rc2, text2 = resume(tools, base, out)
            if rc2 != 0:
                problems.append(f"the restart exited {rc2}: {text2[-400:]}")
            else:
                problems += compare_runs(ref, base / out)
                if robust.partial_files(base / out):
                    problems.append(f"temporary files left: {robust.partial_files(base / out)}")
            report(f"dem: killed before commit {n}", problems)

        # A restart into another folder takes the frames and snapshots before the checkpoint along.
        n = picks[len(picks) // 2]
        rc, text = dem(tools, base, "moved-from", env={"NEEDLE_FAULT_KILL_AT_COMMIT": str(n)})
        rc2, text2 = dem(tools, base, "moved-to", ["--restart", "moved-from/checkpoint.bin"])
        report(f"dem: killed before commit {n}, restarted into another folder",
               [f"the restart exited {rc2}: {text2[-400:]}"] if rc2 else compare_runs(ref, base / "moved-to"))

        rng = random.Random(a.seed)
        for k in range(a.timed):
            out = f"t{k}"
            delay = rng.uniform(0.15, 1.1)
            p = subprocess.Popen([tools.dem, "run", "scene.json", "-o", out, "-q", "-t", "1"], cwd=base,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(delay)
            p.send_signal(signal.SIGKILL)
            p.wait()
            problems = [] if p.returncode != -signal.SIGKILL else looks_incomplete(base / out)
            rc2, text2 = resume(tools, base, out)
            problems += [f"the restart exited {rc2}: {text2[-400:]}"] if rc2 else compare_runs(ref, base / out)
            report(f"dem: killed after {delay:.2f} s", problems)

        # needle-extract writes the sidecar, then kernels.json; needle-pbm one file.
        k = fx.case_dir("tools")
        write_json(k / "run.json", robust.mutated(fx.run_file, "/initial/file", str(fx.dir / "run" / "dem.h5")))
        ref_k = (fx.dir / "kernels.json")
        for n in (1, 2):
            rc, text = robust.run([tools.extract, str(fx.dir / "run" / "dem.h5"), "-o", f"k{n}.json", "-q"], cwd=k,
                                  env={"NEEDLE_FAULT_KILL_AT_COMMIT": str(n)})
            problems = [] if rc == -signal.SIGKILL else [f"exit {rc}"]
            if (k / f"k{n}.json").exists():
                problems.append("kernels.json exists after the kill")
            rc2, text2 = robust.run([tools.extract, str(fx.dir / "run" / "dem.h5"), "-o", f"k{n}.json", "-q"], cwd=k)
            if rc2 != 0 or robust.partial_files(k):
                problems.append(f"the rerun exited {rc2} or left temporaries: {text2[-300:]}")
            report(f"needle-extract: killed before commit {n}", problems)
        rc, text = robust.run([tools.pbm, "run", "-k", str(ref_k), "-c", "run.json", "-o", "p.h5", "-q"], cwd=k,
                              env={"NEEDLE_FAULT_KILL_AT_COMMIT": "1"})
        problems = [] if rc == -signal.SIGKILL else [f"exit {rc}"]
        if (k / "p.h5").exists():
            problems.append("pbm.h5 exists after the kill")
        rc2, text2 = robust.run([tools.pbm, "run", "-k", str(ref_k), "-c", "run.json", "-o", "p.h5"], cwd=k)
        if rc2 != 0 or robust.partial_files(k) or "interrupted run" not in text2:
            problems.append(f"the rerun exited {rc2}, left temporaries or did not report the one removed: {text2[-300:]}")
        report("needle-pbm: killed before its commit", problems)
    finally:
        fx.close()
    print(f"{points - failures}/{points} kill points leave nothing complete-looking and resume to the same bits")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
