#!/usr/bin/env python3
"""The PBM peer: the same discrete system that needle-bench-pbm exports (--peer-h5), solved the
way a user would otherwise write it, with SciPy's solve_ivp(method="BDF") and an analytic dense
Jacobian. Prints wall time and error against the exact solution, and compares with
needle-bench-pbm's CSV at equal error.

Needs Debian's python3-scipy, python3-h5py and python3-numpy (only for this benchmark).
Usage: scipy_peer.py PEER.h5 NEEDLE.csv [--rtols 1e-4,1e-6,1e-8] [--max-classes 400]
"""
import argparse
import csv
import statistics
import time

import h5py
import numpy as np
from scipy.integrate import solve_ivp


def solve(g, rtol, atol_rel, analytic_jac):
    net = g["net"][...]
    s = g["s"][...]
    N0 = g["N0"][...]
    times = g["times"][...]
    dWdt = float(g.attrs["dWdt"])
    p = float(g.attrs["p"])
    total = float(g.attrs["total"])

    def rates(t):
        return s * dWdt * (dWdt * t) ** p

    def rhs(t, N):
        return net @ (rates(t) * N)

    def jac(t, N):
        return net * rates(t)[None, :]

    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (times[0], times[-1]), N0, method="BDF", t_eval=times, rtol=rtol,
                    atol=atol_rel * total, jac=jac if analytic_jac else None)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(sol.message)
    err = np.max(np.abs(sol.y.T - g["exact"][...])) / total
    return wall, err, sol.nfev


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("peer_h5")
    ap.add_argument("needle_csv")
    ap.add_argument("--rtols", default="1e-4,1e-6,1e-8")
    ap.add_argument("--atol-rel", type=float, default=1e-12, help="atol as a fraction of the total number (needle-pbm's default)")
    ap.add_argument("--max-classes", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--jac", choices=["analytic", "numerical"], default="analytic",
                    help="give solve_ivp the analytic dense Jacobian, or let it difference the RHS (its default)")
    args = ap.parse_args()

    ours = {}
    with open(args.needle_csv) as f:
        for row in csv.DictReader(f):
            if row["solver"] == "triangular":
                ours.setdefault(int(row["classes"]), []).append((float(row["max_error_over_total"]), float(row["wall_s"]),
                                                                 float(row["rtol"]), float(row["floor_s"])))

    print(f"SciPy solve_ivp(BDF), {args.jac} Jacobian, atol = {args.atol_rel:g} x total\n")
    print("| classes | SciPy rtol | SciPy wall s (median) | SciPy RHS evals | SciPy max error / total | needle-pbm rtol at <= that error | needle-pbm wall s | speed-up | speed-up if CVODE cost nothing |")
    print("|---|---|---|---|---|---|---|---|---|")
    with h5py.File(args.peer_h5, "r") as h5:
        for name in sorted(h5.keys(), key=lambda k: int(k[1:])):
            n = int(name[1:])
            if n > args.max_classes:
                continue
            for rtol in [float(r) for r in args.rtols.split(",")]:
                runs = [solve(h5[name], rtol, args.atol_rel, args.jac == "analytic") for _ in range(args.repeats)]
                wall = statistics.median(r[0] for r in runs)
                err, nfev = runs[0][1], runs[0][2]
                # needle-pbm's fastest setting that is at least as accurate.
                candidates = [o for o in ours.get(n, []) if o[0] <= err]
                if candidates:
                    e, w, r, fl = min(candidates, key=lambda o: o[1])
                    print(f"| {n} | {rtol:.0e} | {wall:.4f} | {nfev} | {err:.2e} | {r:.0e} ({e:.1e}) | {w:.5f} | {wall / w:.0f}x | {wall / fl:.0f}x |")
                else:
                    print(f"| {n} | {rtol:.0e} | {wall:.4f} | {nfev} | {err:.2e} | none as accurate | - | - | - |")


if __name__ == "__main__":
    main()
