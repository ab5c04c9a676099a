#!/usr/bin/python3
"""Paper Figs. 14 and 19 from the initial-distribution sweep (data/workflows/sweep-initial.yaml):
Gaussian initial AR of mean 8, 10, 12 (sd 2) and of sd 1, 1.5, 2 (mean 10) on the half-size cell.

  /usr/bin/python3 bench/paper/fig14_19.py --sweep run/sweep-initial --out bench/results

Fig. 14: the mean and sd of AR against W per start, and a log-normal (Eq. 13) fitted to each
final distribution; do the starts approach one distribution? Judged against the spread between
seeds of one start (--seeds: runs of one Gaussian start with other seeds). Fig. 19: the scaled
rate S_i exp(-0.5 AR_i) of parents AR 6, 8, 10 against the system's mean AR, from each run's
kernels.h5 (needle-extract's per-interval S_work; one c for all starts, the paper's), and its
slope in the mean AR per start, and whether the starts share one curve: a likelihood-ratio test
on the break counts (rate_collapse.py), judged against the same test between seeds of one start
(--seed-kernels: their kernels.h5).
Writes paper-fig14-19.md, .json and .svg into --out.
"""
import argparse
import json
import pathlib
import shlex
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import rate_collapse  # noqa: E402

FAMILIES = {"mean": ["m8", "m10", "m12"], "sd": ["sd1", "sd15", "m10"]}


def history(dem):
    with h5py.File(dem, "r") as f:
        h = f["histograms"]
        W, mean, sd, counts, edges = h["work"][...], h["mean_ar"][...], h["sd_ar"][...], h["counts"][...], h["edges"][...]
    start = np.where(W <= 0)[0][-1]
    return {"work": W[start:], "mean_ar": mean[start:], "sd_ar": sd[start:], "final_counts": counts[-1], "edges": edges}


def lognormal(counts, edges):
    """Eq. 13 fitted by the moments of ln AR over the classes (class centres), and the total
    variation between its class probabilities and the histogram's."""
    from math import erf, log, sqrt
    c = 0.5 * (edges[1:] + edges[:-1])
    p = counts / counts.sum()
    a = float(np.sum(p * np.log(c)))
    b = float(np.sqrt(np.sum(p * (np.log(c) - a) ** 2)))
    cdf = [0.5 * (1 + erf((log(e) - a) / (b * sqrt(2)))) if e > 0 else 0.0 for e in edges]
    q = np.diff(cdf)
    return {"a": a, "b": b, "total_variation": 0.5 * float(np.sum(np.abs(p - q / q.sum())))}


C_COMMON = 0.5  # one scaling for every start, the paper's exp(-0.5 AR) (Fig. 19's axis)


def scaled_rates(kernels_h5):
    with h5py.File(kernels_h5, "r") as f:
        pivots_ = f["classes"]["pivot"][...]
        S = f["rates"]["S_work"][...] * np.exp(-C_COMMON * pivots_)[None, :]
        ev = f["rates"]["events"][...]
        mean_ar = f["intervals"]["mean_ar"][...]
        pivots = f["classes"]["pivot"][...]
    out = {}
    for ar in (6, 8, 10):
        k = int(np.argmin(np.abs(pivots - ar)))
        out[ar] = {"mean_ar": mean_ar.tolist(), "S_scaled": np.nan_to_num(S[:, k], nan=0.0).tolist(), "events": ev[:, k].tolist()}
    return out


def slope(rates):
    """d ln(S scaled)/d(mean AR) by least squares over the intervals with breaks, all three parents."""
    x, y, w = [], [], []
    for r in rates.values():
        for m, s, e in zip(r["mean_ar"], r["S_scaled"], r["events"]):
            if e > 0 and s > 0:
                x.append(m)
                y.append(np.log(s))
                w.append(e)
    if len(x) < 3:
        return None
    return float(np.polyfit(x, y, 1, w=np.sqrt(w))[0])


def figure(runs, spec, path):
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for k, name in enumerate(n for n in spec["variants"] if n in runs):
        r, colour = runs[name], f"C{k}"
        axes[0].plot(r["work"], r["mean_ar"], color=colour, label=spec["variants"][name]["label"])
        axes[1].plot(r["work"], r["sd_ar"], color=colour, label=spec["variants"][name]["label"])
        for ar, mk in ((6, "o"), (8, "s"), (10, "^")):
            q = r["rates"][ar]
            m = np.array(q["events"]) > 0
            axes[2].plot(np.array(q["mean_ar"])[m], np.array(q["S_scaled"])[m], mk, color=colour, ms=3, alpha=0.6,
                         label=spec["variants"][name]["label"] if ar == 8 else None)
    axes[0].set_ylabel("mean AR")
    axes[1].set_ylabel("sd of AR")
    for ax in axes[:2]:
        ax.set_xlabel("W since breakage began")
        ax.legend(fontsize=7)
    axes[2].set_xlabel("system mean AR")
    axes[2].set_ylabel("S_i exp(-0.5 AR_i) per interval")
    axes[2].set_yscale("log")
    axes[2].invert_xaxis()
    axes[2].legend(fontsize=6)
    axes[0].set_title("Fig. 14: mean AR")
    axes[1].set_title("Fig. 14: sd of AR")
    axes[2].set_title("Fig. 19: scaled rates (o AR 6, □ 8, △ 10)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fig19_claims(args, spec, sweep, claims):
    """Fig. 19: one curve of scaled rate against mean AR for every start of a family? The
    likelihood-ratio test (rate_collapse.py) for parents AR 6, 8, 10 together and each alone,
    beside the same test between seeds of one start; claims["fig19_<family>"]."""
    lines = ["", "Fig. 19, one curve per family? Likelihood ratio of a curve per start against one for all "
             "(Poisson counts of breaks per interval and parent class; `bench/paper/rate_collapse.py`):", "",
             "| runs | parents | LR | df | p | slope of ln S in mean AR: common (per run) | ln W takes up |", "|---|---|---|---|---|---|---|"]
    groups = {"seeds of Gaussian 12/2": (None, [pathlib.Path(k) for k in args.seed_kernels])}
    groups.update({f"starts of different {f}": (f, [sweep / n / "kernels.h5" for n in FAMILIES[f]]) for f in FAMILIES})
    yard = None  # the seeds' test of all three parents together
    for label, (fam, files) in groups.items():
        if len(files) < 2 or not all(k.is_file() for k in files):
            continue
        results = {}
        for key, parents in (("all", (6, 8, 10)), ("6", (6,)), ("8", (8,)), ("10", (10,))):
            r = rate_collapse.collapse([rate_collapse.counts(k, parents) for k in files], parents=len(parents))
            results[key] = r
            lines.append(f"| {label} | {', '.join(map(str, parents))} | {r['lr']:.1f} | {r['df']} | {r['p']:.2g} | "
                         f"{r['common_slope']:.2f} ({', '.join(f'{x:.2f}' for x in r['slopes'])}) | {r['work_gain']:.1f} |")
        if fam is None:
            yard = results["all"]
            continue
        verdict = None if yard is None else ("agrees" if results["all"]["p"] >= 0.05 else "disagrees")
        claims[f"fig19_{fam}"] = {"verdict": verdict, "test": results, "seeds": yard,
                                  "poisson_noise": yard is not None and yard["p"] >= 0.05}
    lines += ["", "LR: 2 (ℓ_separate − ℓ_common), χ² with df degrees of freedom where the starts share one curve and the "
              "noise is Poisson (as the seeds' test shows it is when its p is not small). \"ln W takes up\": the rise in "
              "the common curve's likelihood ratio from adding ln W (1 degree of freedom): the part of the difference "
              "that the rate's fall with the work explains."]
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", default="run/sweep-initial")
    ap.add_argument("--config", default="data/workflows/sweep-initial.yaml")
    ap.add_argument("--seeds", nargs="+", default=[], help="dem.h5 of one Gaussian start with other seeds (the yardstick)")
    ap.add_argument("--seed-kernels", nargs="+", default=[], help="kernels.h5 of one start with other seeds (Fig. 19's yardstick)")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    import yaml

    spec = yaml.safe_load(pathlib.Path(args.config).read_text())
    sweep, out = pathlib.Path(args.sweep), pathlib.Path(args.out)
    runs = {}
    for name in spec["variants"]:
        d = sweep / name
        if (d / "dem.h5").is_file() and (d / "kernels.h5").is_file():
            r = history(d / "dem.h5")
            r["lognormal"] = lognormal(r["final_counts"], r["edges"])
            r["rates"] = scaled_rates(d / "kernels.h5")
            r["rate_slope_in_mean_ar"] = slope(r["rates"])
            runs[name] = r
    finals = [history(pathlib.Path(s))["mean_ar"][-1] for s in args.seeds]
    finals_sd = [history(pathlib.Path(s))["sd_ar"][-1] for s in args.seeds]
    k = np.sqrt(2.0)  # a difference of two single runs
    tol_m = 2 * k * float(np.std(finals, ddof=1)) if len(finals) > 1 else None
    tol_s = 2 * k * float(np.std(finals_sd, ddof=1)) if len(finals_sd) > 1 else None
    claims = {}
    lines = ["# Paper Figs. 14 and 19: Gaussian starts on the half-size cell", "", f"`/usr/bin/python3 {shlex.join(sys.argv)}`", "",
             "| start | breaks | final mean AR | final sd of AR | log-normal a, b (Eq. 13) | its total variation | "
             "d ln(S scaled)/d(mean AR) |", "|---|---|---|---|---|---|---|"]
    for name, r in runs.items():
        ln = r["lognormal"]
        sl = r["rate_slope_in_mean_ar"]
        lines.append(f"| {spec['variants'][name]['label']} | {int(sum(sum(q['events']) for q in r['rates'].values()))} (AR 6, 8, 10) | "
                     f"{r['mean_ar'][-1]:.2f} | {r['sd_ar'][-1]:.2f} | {ln['a']:.3f}, {ln['b']:.3f} | {ln['total_variation']:.3f} | "
                     f"{'–' if sl is None else f'{sl:.2f}'} |")
    for fam, names in FAMILIES.items():
        if not all(n in runs for n in names):
            continue
        m = [runs[n]["mean_ar"][-1] for n in names]
        s = [runs[n]["sd_ar"][-1] for n in names]
        spread_m, spread_s = max(m) - min(m), max(s) - min(s)
        initial = [runs[n]["mean_ar"][0] for n in names]
        v = None
        if tol_m is not None:
            v = "agrees" if spread_m <= tol_m and spread_s <= tol_s else \
                "partly" if spread_m < max(initial) - min(initial) else "disagrees"
        claims[fam] = {"verdict": v, "final_mean_ar": m, "final_sd_ar": s, "initial_mean_ar": initial,
                       "tolerance_mean": tol_m, "tolerance_sd": tol_s}
    lines += [""]
    for fam, c in claims.items():
        lines.append(f"- Starts of different {fam}: final mean AR {', '.join(f'{x:.2f}' for x in c['final_mean_ar'])} (from "
                     f"{', '.join(f'{x:.2f}' for x in c['initial_mean_ar'])}), sd {', '.join(f'{x:.2f}' for x in c['final_sd_ar'])}; "
                     f"twice the sd of a difference between seeds: {c['tolerance_mean'] and round(c['tolerance_mean'], 2)}, "
                     f"{c['tolerance_sd'] and round(c['tolerance_sd'], 2)}: **{c['verdict']}**"
                     + (" (the spread shrank but is not yet within the seeds')" if c["verdict"] == "partly" else "") + ".")
    lines += fig19_claims(args, spec, sweep, claims)
    lines += ["", "![Figs. 14 and 19](paper-fig14-19.svg)", ""]
    figure(runs, spec, out / "paper-fig14-19.svg")
    result = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "claims": claims,
              "runs": {n: {"final_mean_ar": float(r["mean_ar"][-1]), "final_sd_ar": float(r["sd_ar"][-1]),
                           "lognormal": r["lognormal"], "rate_slope_in_mean_ar": r["rate_slope_in_mean_ar"]}
                       for n, r in runs.items()}}
    (out / "paper-fig14-19.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "paper-fig14-19.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
