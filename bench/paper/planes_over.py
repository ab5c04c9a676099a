#!/usr/bin/python3
"""The paper's section 3.2: "the probability of a particle breaking simultaneously at multiple
breakage planes is very small (< 1 %)". From the breaks of needle-dem runs (dem.h5 /events):
the share of breaks with more than one plane over strength, and with more than one separate
place over strength (runs of neighbouring planes), with a binomial standard error.

    /usr/bin/python3 bench/paper/planes_over.py --run "LABEL=RUN/dem.h5" ... \\
        --out bench/results/paper-planes-over.md

Writes the table as Markdown and the numbers as JSON beside it (same name, .json).
"""
import argparse
import json
import math
import pathlib
import shlex
import sys

import h5py
import numpy as np


def shares(dem):
    with h5py.File(dem, "r") as f:
        e = f["events"]
        if "planes_over_strength" not in e:
            sys.exit(f"{dem}: /events/planes_over_strength missing (a run of an older needle-dem)")
        planes, places = e["planes_over_strength"][...], e["places_over_strength"][...]
        test_every = int(e.attrs.get("test_every", 1))
    n = len(planes)

    def share(mask):
        p = float(mask.mean()) if n else float("nan")
        return {"share": p, "se": math.sqrt(p * (1 - p) / n) if n else float("nan")}
    return {"breaks": n, "test_every": test_every, "several_planes": share(planes > 1),
            "several_places": share(places > 1), "planes_median": float(np.median(planes)) if n else None,
            "planes_max": int(planes.max()) if n else None}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="append", required=True, help="LABEL=path/to/dem.h5")
    ap.add_argument("--out", required=True, help="Markdown file; the JSON goes beside it")
    args = ap.parse_args()
    runs = {}
    for r in args.run:
        label, _, path = r.partition("=")
        if not path:
            ap.error(f"--run {r!r}: expected LABEL=path/to/dem.h5")
        runs[label] = {"dem": path, **shares(path)}
    out = pathlib.Path(args.out)
    command = "/usr/bin/python3 " + shlex.join(sys.argv)
    pct = lambda s: f"{100 * s['share']:.1f} ± {100 * s['se']:.1f} %"  # noqa: E731
    lines = ["# Breaks with more than one plane over strength (paper section 3.2: < 1 %)", "", f"`{command}`", "",
             "A plane is over strength where σ/σ_Y or τ/τ_Y exceeds 1 (Eqs. 3-4) on the step the break is found; "
             "a place is a run of neighbouring planes over strength. The particle breaks once, at the plane of the "
             "largest ratio.", "",
             "| run | breaks | tested every | > 1 plane over | > 1 separate place over | planes over: median, max |",
             "|---|---|---|---|---|---|"]
    for label, r in runs.items():
        lines.append(f"| {label} | {r['breaks']} | {r['test_every']} step{'s' if r['test_every'] > 1 else ''} | {pct(r['several_planes'])} | "
                     f"{pct(r['several_places'])} | {r['planes_median']:.0f}, {r['planes_max']} |")
    out.write_text("\n".join(lines) + "\n")
    out.with_suffix(".json").write_text(json.dumps({"command": command, "runs": runs}, indent=1) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
