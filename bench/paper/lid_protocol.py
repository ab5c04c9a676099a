#!/usr/bin/python3
"""When a run's bed came under the lid, against when breakage began (paper section 3.5: particles
break only once the bed is steady under the lid, generally after two blade revolutions).

  /usr/bin/python3 bench/paper/lid_protocol.py RUN/dem.h5 [RUN2/dem.h5 ...]

prints a Markdown table, one row per run: the time the lid force first reaches 90 % of its servo
target (σ_lid times the lid's area, from the scene), when breakage began, and the impeller
revolutions in between (negative: breakage began before the lid carried its load, while W
already counted σ_lid). From dem.h5's /series (lid_force, time), /phases and /scene only.
"""
import json
import sys

import h5py
import numpy as np


def lid_target(scene):
    """The lid servo's target force (N) of the first phase that sets one, and the agitation speed
    (rev/s) of the first phase that rotates a wall."""
    force, rev_s = None, None
    for ph in scene["phases"]:
        for act in (ph.get("walls") or {}).values():
            sv = act.get("servo")
            if sv and force is None:
                force = sv["force"] if "force" in sv else sv["stress"] * sv["area"]
            rot = act.get("rotate")
            if rot and rev_s is None:
                rev_s = rot["rpm"] / 60 if "rpm" in rot else rot["rad_s"] / (2 * np.pi)
    return force, rev_s


def row(path):
    with h5py.File(path, "r") as f:
        raw = f["scene/json"][()]
        scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
        t, lid = f["series/time"][...], f["series/lid_force"][...]
        names = [x.decode() if isinstance(x, bytes) else str(x) for x in f["phases/name"][...]]
        starts = f["phases/start_time"][...]
    target, rev_s = lid_target(scene)
    breaking = [k for k, ph in enumerate(scene["phases"]) if ph.get("breakage")]
    if target is None or rev_s is None or not breaking or breaking[0] >= len(starts):
        sys.exit(f"lid_protocol.py: {path}: needs a lid servo, a rotating wall and a breakage phase that began")
    t_break = float(starts[breaking[0]])
    loaded = np.nonzero(lid >= 0.9 * target)[0]
    t_load = float(t[loaded[0]]) if loaded.size else float("nan")
    return {"run": path, "target_N": target, "lid_loaded_s": t_load, "breakage_s": t_break,
            "phase_before": names[breaking[0] - 1] if breaking[0] > 0 else "–",
            "revolutions_loaded": (t_break - t_load) * rev_s}


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| run | lid target (N) | lid at 90 % of it (s) | breakage begins (s) | revolutions under the load before breakage |")
    print("|---|---|---|---|---|")
    for p in sys.argv[1:]:
        r = row(p)
        print(f"| `{r['run']}` | {r['target_N']:.3g} | {r['lid_loaded_s']:.3f} | {r['breakage_s']:.3f} | "
              f"{r['revolutions_loaded']:+.2f} |")


if __name__ == "__main__":
    main()
