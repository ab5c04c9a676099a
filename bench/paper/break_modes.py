#!/usr/bin/env python3
"""Which strength criterion breaks the rods (paper section 3.2): per dem.h5, the breaks by mode
(1: tensile, Eq. 3, sigma over the tensile strength; 2: shear, Eq. 4, tau over the shear
strength) and the shear stress at the breaking plane against the normal stress there, tau/sigma.
If no break is by shear and tau stays well below sigma, the kernels depend on the strength model
only through the tensile strength.

Needs python3-h5py. Usage (from the repository root):
  /usr/bin/python3 bench/paper/break_modes.py RUN/dem.h5 [RUN/dem.h5 ...] [--out FILE.md]
"""
import argparse
import sys

import h5py
import numpy as np


def modes(path):
    with h5py.File(path, "r") as f:
        e = f["events"]
        mode, sigma, tau = e["mode"][:], e["sigma_max"][:], e["tau_max"][:]
    if mode.size == 0:
        return {"events": 0}
    ratio = tau / sigma
    return {"events": int(mode.size), "tensile": int((mode == 1).sum()), "shear": int((mode == 2).sum()),
            "tau_over_sigma_median": float(np.median(ratio)), "tau_over_sigma_99": float(np.quantile(ratio, 0.99)),
            "tau_over_sigma_max": float(ratio.max())}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dem", nargs="+", help="dem.h5 files")
    ap.add_argument("--out", help="write the table here too")
    a = ap.parse_args()
    lines = ["# Which strength criterion breaks the rods (paper section 3.2)", "",
             f"`/usr/bin/python3 bench/paper/break_modes.py {' '.join(a.dem)}{' --out ' + a.out if a.out else ''}`", "",
             "The shear strength is the tensile strength in every shipped scene (neither sets `shear_strength`), so τ/σ at "
             "a break, where σ has just reached the strength, is also τ over the shear strength.", "",
             "| run | breaks | tensile (Eq. 3) | shear (Eq. 4) | τ/σ at the breaking plane: median | 99th percentile | largest |",
             "|---|---|---|---|---|---|---|"]
    for path in a.dem:
        m = modes(path)
        if m["events"] == 0:
            lines.append(f"| `{path}` | 0 | | | | | |")
            continue
        lines.append(f"| `{path}` | {m['events']} | {m['tensile']} | {m['shear']} | {m['tau_over_sigma_median']:.3f} | "
                     f"{m['tau_over_sigma_99']:.3f} | {m['tau_over_sigma_max']:.3f} |")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if a.out:
        open(a.out, "w").write(text)


if __name__ == "__main__":
    sys.exit(main())
