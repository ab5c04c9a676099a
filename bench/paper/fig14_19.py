#!/usr/bin/python3
"""Paper Figs. 14 and 19 from the initial-distribution sweep (data/workflows/sweep-initial.yaml):
Gaussian initial AR of mean 8, 10, 12 (sd 2) and of sd 1, 1.5, 2 (mean 10) on the half-size cell.

  /usr/bin/python3 bench/paper/fig14_19.py --sweep run/sweep-initial-s1 run/sweep-initial-s2 \
      run/sweep-initial-s3 --out bench/results

Fig. 14: the mean and sd of AR against W per start, and a log-normal (Eq. 13) fitted to each
final distribution; do the starts approach one distribution? With several --sweep (the same sweep
with other seeds: data/workflows/seed2.yaml) each start's final mean and sd are averaged over
the seeds and judged against the seeds' sd pooled over the starts; with one, against --seeds
(runs of one Gaussian start with other seeds). Fig. 19: the scaled rate S_i exp(-0.5 AR_i) of
parents AR 6, 8, 10 against the system's mean AR, from each run's kernels.h5 (needle-extract's
per-interval S_work; one c for all starts, the paper's), and its slope in the mean AR per start,
and whether the starts share one curve: a likelihood-ratio test on the break counts
(rate_collapse.py), one per seed and summed over the seeds (independent runs: the statistics and
their degrees of freedom add), judged against the same test between the seeds of each start
(with one --sweep: --seed-kernels, kernels.h5 of one start with other seeds).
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
matplotlib.rcParams["svg.hashsalt"] = "needlebreak"  # the same figure gives the same file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import families  # noqa: E402  (the seeds' pooled sd)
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


def figure(runs_by_seed, spec, path):
    """Mean and sd of AR of every seed (the first thick), and the first seed's scaled rates."""
    runs = runs_by_seed[0]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for k, name in enumerate(n for n in spec["variants"] if n in runs):
        r, colour = runs[name], f"C{k}"
        for s, other in enumerate(runs_by_seed):
            if name in other:
                label = spec["variants"][name]["label"] if s == 0 else None
                axes[0].plot(other[name]["work"], other[name]["mean_ar"], color=colour, lw=1.5 if s == 0 else 0.6, label=label)
                axes[1].plot(other[name]["work"], other[name]["sd_ar"], color=colour, lw=1.5 if s == 0 else 0.6, label=label)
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
    axes[2].set_title("Fig. 19: scaled rates (o AR 6, □ 8, △ 10), first seed")
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None})
    plt.close(fig)


def summed(tests):
    """Independent likelihood-ratio tests as one: the statistics and degrees of freedom add."""
    lr, df = sum(t["lr"] for t in tests), sum(t["df"] for t in tests)
    lw, dw = sum(t["lr_with_work"] for t in tests), sum(t["df_with_work"] for t in tests)
    return {"lr": lr, "df": df, "p": rate_collapse.chi2_sf(lr, df), "tests": len(tests),
            "common_slope": float(np.mean([t["common_slope"] for t in tests])), "slopes": tests[0]["slopes"],
            "work_gain": sum(t["work_gain"] for t in tests),
            "lr_with_work": lw, "df_with_work": dw, "p_with_work": rate_collapse.chi2_sf(lw, dw)}


PARENTS = (("all", (6, 8, 10)), ("6", (6,)), ("8", (8,)), ("10", (10,)))


def tested(groups):
    """The collapse test of each group of kernels.h5 (runs that should share one curve), by parent
    set, summed over the groups; None where a group lacks a file."""
    if not groups or any(len(g) < 2 or not all(k.is_file() for k in g) for g in groups):
        return None
    return {key: summed([rate_collapse.collapse([rate_collapse.counts(k, parents) for k in g], parents=len(parents))
                         for g in groups]) for key, parents in PARENTS}


def fig19_claims(args, spec, sweeps, claims):
    """Fig. 19: one curve of scaled rate against mean AR for every start of a family? The
    likelihood-ratio test (rate_collapse.py) for parents AR 6, 8, 10 together and each alone, per
    seed and summed over the seeds, beside the same test between the seeds of each start;
    claims["fig19_<family>"]."""
    lines = ["", "Fig. 19, one curve per family? Likelihood ratio of a curve per start against one for all "
             "(Poisson counts of breaks per interval and parent class; `bench/paper/rate_collapse.py`), summed over "
             f"{len(sweeps)} seed(s):", "",
             "| runs | parents | LR | df | p | with ln W in both: LR, df, p | slope of ln S in mean AR: common (per run of the first group) |",
             "|---|---|---|---|---|---|---|"]
    if len(sweeps) > 1:
        names = [n for n in spec["variants"]]
        yard_groups = [[sw / n / "kernels.h5" for sw in sweeps] for n in names]
        yard_label = f"seeds of each start ({len(names)} starts)"
    else:
        yard_groups = [[pathlib.Path(k) for k in args.seed_kernels]]
        yard_label = "seeds of Gaussian 12/2"
    groups = {yard_label: (None, yard_groups)}
    groups.update({f"starts of different {f}": (f, [[sw / n / "kernels.h5" for n in FAMILIES[f]] for sw in sweeps])
                   for f in FAMILIES})
    yard = yard_by_parent = None  # the seeds' test of all three parents together, and by parent set
    for label, (fam, g) in groups.items():
        results = tested(g)
        if results is None:
            continue
        for key, parents in PARENTS:
            r = results[key]
            lines.append(f"| {label} | {', '.join(map(str, parents))} | {r['lr']:.1f} | {r['df']} | {r['p']:.2g} | "
                         f"{r['lr_with_work']:.1f}, {r['df_with_work']}, {r['p_with_work']:.2g} | "
                         f"{r['common_slope']:.2f} ({', '.join(f'{x:.2f}' for x in r['slopes'])}) |")
        if fam is None:
            yard, yard_by_parent = results["all"], results
            continue
        verdict = None if yard is None else ("agrees" if results["all"]["p"] >= 0.05 else "disagrees")
        claims[f"fig19_{fam}"] = {"verdict": verdict, "test": results, "seeds": yard, "seeds_by_parent": yard_by_parent,
                                  "poisson_noise": yard is not None and yard["p"] >= 0.05}
    lines += ["", "LR: 2 (ℓ_separate − ℓ_common), χ² with df degrees of freedom where the starts share one curve and the "
              "noise is Poisson (as the seeds' test shows it is when its p is not small). \"With ln W in both\": the same "
              "test with a term in ln W added to the common curve and to each start's: whether the starts share one "
              "curve once the rate may also fall with the work (a large p there: the work since breakage began "
              "accounts for the difference). That test is calibrated only where the seeds' rows give a large p too: "
              "within one run the mean AR and ln W move together, so a curve per run can trade one for the other."]
    return lines


def read_start(d):
    r = history(d / "dem.h5")
    r["lognormal"] = lognormal(r["final_counts"], r["edges"])
    r["rates"] = scaled_rates(d / "kernels.h5")
    r["rate_slope_in_mean_ar"] = slope(r["rates"])
    return r


def tolerances(runs_by_seed, seed_dems):
    """Twice the sd of a difference of two starts' final mean and sd of AR: of their means over
    the seeds (the seeds' sd pooled over the starts), or with one seed of two single runs (--seeds)."""
    if len(runs_by_seed) > 1:
        names = [n for n in runs_by_seed[0] if all(n in runs for runs in runs_by_seed)]
        p = families.pooled({n: [runs[n] for runs in runs_by_seed] for n in names})
        return 2 * p["sd_of_final_mean"], 2 * p["sd_of_final_sd"]
    if len(seed_dems) < 2:
        return None, None
    h = [history(pathlib.Path(x)) for x in seed_dems]
    k = 2 * np.sqrt(2.0)  # a difference of two single runs
    return k * float(np.std([x["mean_ar"][-1] for x in h], ddof=1)), k * float(np.std([x["sd_ar"][-1] for x in h], ddof=1))


def mean_of(runs_by_seed, name, get):
    return float(np.mean([get(runs[name]) for runs in runs_by_seed if name in runs]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", nargs="+", default=["run/sweep-initial"], help="the sweep; repeat with other seeds")
    ap.add_argument("--config", default="data/workflows/sweep-initial.yaml")
    ap.add_argument("--seeds", nargs="+", default=[], help="with one --sweep: dem.h5 of one Gaussian start with other seeds")
    ap.add_argument("--seed-kernels", nargs="+", default=[], help="with one --sweep: their kernels.h5 (Fig. 19's yardstick)")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    import yaml

    spec = yaml.safe_load(pathlib.Path(args.config).read_text())
    sweeps, out = [pathlib.Path(x) for x in args.sweep], pathlib.Path(args.out)
    runs_by_seed = [{n: read_start(sw / n) for n in spec["variants"]
                     if (sw / n / "dem.h5").is_file() and (sw / n / "kernels.h5").is_file()} for sw in sweeps]
    runs = runs_by_seed[0]
    tol_m, tol_s = tolerances(runs_by_seed, args.seeds)
    claims = {}
    per = f"mean of {len(sweeps)} seeds" if len(sweeps) > 1 else "one seed"
    lines = ["# Paper Figs. 14 and 19: Gaussian starts on the half-size cell", "", f"`/usr/bin/python3 {shlex.join(sys.argv)}`", "",
             f"Each start's numbers: the {per}.", "",
             "| start | breaks | final mean AR | final sd of AR | log-normal a, b (Eq. 13) | its total variation | "
             "d ln(S scaled)/d(mean AR) |", "|---|---|---|---|---|---|---|"]
    for name in runs:
        sl = [r[name]["rate_slope_in_mean_ar"] for r in runs_by_seed if name in r and r[name]["rate_slope_in_mean_ar"] is not None]
        get = lambda k: mean_of(runs_by_seed, name, k)  # noqa: E731
        breaks = get(lambda r: sum(sum(q["events"]) for q in r["rates"].values()))
        lines.append(f"| {spec['variants'][name]['label']} | {breaks:.0f} (AR 6, 8, 10) | {get(lambda r: r['mean_ar'][-1]):.2f} | "
                     f"{get(lambda r: r['sd_ar'][-1]):.2f} | {get(lambda r: r['lognormal']['a']):.3f}, "
                     f"{get(lambda r: r['lognormal']['b']):.3f} | {get(lambda r: r['lognormal']['total_variation']):.3f} | "
                     f"{'–' if not sl else f'{np.mean(sl):.2f}'} |")
    for fam, names in FAMILIES.items():
        if not all(n in runs for n in names):
            continue
        m = [mean_of(runs_by_seed, n, lambda r: r["mean_ar"][-1]) for n in names]
        s = [mean_of(runs_by_seed, n, lambda r: r["sd_ar"][-1]) for n in names]
        spread_m, spread_s = max(m) - min(m), max(s) - min(s)
        initial = [mean_of(runs_by_seed, n, lambda r: r["mean_ar"][0]) for n in names]
        initial_sd = [mean_of(runs_by_seed, n, lambda r: r["sd_ar"][0]) for n in names]
        # The quantity the family varies (the mean or the sd of AR): has its spread shrunk?
        varied, start = (s, initial_sd) if fam == "sd" else (m, initial)
        v = None
        if tol_m is not None:
            v = "agrees" if spread_m <= tol_m and spread_s <= tol_s else \
                "partly" if max(varied) - min(varied) < max(start) - min(start) else "disagrees"
        lognormal_tv = [mean_of(runs_by_seed, n, lambda r: r["lognormal"]["total_variation"]) for n in names]
        claims[fam] = {"verdict": v, "final_mean_ar": m, "final_sd_ar": s, "initial_mean_ar": initial, "initial_sd_ar": initial_sd,
                       "tolerance_mean": tol_m, "tolerance_sd": tol_s, "seeds": len(sweeps), "lognormal_tv": lognormal_tv}
    lines += [""]
    yard = "the seeds' sd pooled over the starts, for a difference of two means" if len(sweeps) > 1 else \
        "the sd of a difference between seeds"
    for fam, c in claims.items():
        lines.append(f"- Starts of different {fam}: final mean AR {', '.join(f'{x:.2f}' for x in c['final_mean_ar'])} (from "
                     f"{', '.join(f'{x:.2f}' for x in c['initial_mean_ar'])}), sd {', '.join(f'{x:.2f}' for x in c['final_sd_ar'])}; "
                     f"twice {yard}: {c['tolerance_mean'] and round(c['tolerance_mean'], 2)}, "
                     f"{c['tolerance_sd'] and round(c['tolerance_sd'], 2)}: **{c['verdict']}**"
                     + (f" (the spread of the {fam} of AR shrank but is not yet within the seeds')" if c["verdict"] == "partly"
                        else "") + ".")
    lines += fig19_claims(args, spec, sweeps, claims)
    lines += ["", "![Figs. 14 and 19](paper-fig14-19.svg)", ""]
    figure(runs_by_seed, spec, out / "paper-fig14-19.svg")
    result = {"command": "/usr/bin/python3 " + shlex.join(sys.argv), "seeds": len(sweeps), "claims": claims,
              "runs_by_seed": [{n: {"final_mean_ar": float(r["mean_ar"][-1]), "final_sd_ar": float(r["sd_ar"][-1]),
                                    "lognormal": r["lognormal"], "rate_slope_in_mean_ar": r["rate_slope_in_mean_ar"]}
                                for n, r in rs.items()} for rs in runs_by_seed]}
    (out / "paper-fig14-19.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "paper-fig14-19.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
