#!/usr/bin/python3
"""Why needle-dem's breakage kernels differ from the paper's (issue: the paper's studies, item 3).

From one dem.h5 it writes a Markdown table, a JSON file and two SVG figures:
  1. needle-extract's likelihood fit beside the paper's own method (Eq. 12 and Fig. 18's
     collapse and power fit) under each reading of Eq. 12 (interval, net, cumulative);
  2. the anatomy of the rate: first-generation particles against daughters, daughters by age
     (work since their birth), and the burst of breaks when breakage is switched on, all in the
     classes the paper fits (AR 6-10) so that the AR dependence does not confound them.

  /usr/bin/python3 bench/paper/kernel_study.py --build build --dem run/pipeline/dem.h5 \
      [--dem SEED2/dem.h5 ...] --name default --out bench/results

With several --dem (seeds of one scene) it adds each quantity's mean and sd between runs.

Rates are breaks per unit dimensionless work per particle: events / (particle-W exposure),
exposures exact from the event log (each particle's birth and death W).
"""
import argparse
import json
import pathlib
import shlex
import subprocess
import sys
import tempfile

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

READINGS = ("interval", "net", "cumulative")
PAPER = {"A": 0.055, "p": 0.5, "c": 0.5}


def extract(exe, dem, reading, workdir):
    out = pathlib.Path(workdir) / f"kernels-{reading}.json"
    cmd = [exe, str(dem), "-o", str(out), "--paper-reading", reading, "-q", "--accept-unconverged", "--allow-sparse"]
    subprocess.run(cmd, check=True)
    k = json.loads(out.read_text())
    with h5py.File(out.with_suffix(".h5"), "r") as f:
        g = f["paper_method"]
        cells = {n: g[n][...] for n in ("work", "parent_ar", "S")}
    return k, cells


def lifetimes(dem):
    """Per-particle records (class AR, generation, W born, W died or None) and the run's W range."""
    with h5py.File(dem, "r") as f:
        e = {n: f["events"][n][...] for n in ("work", "parent_id", "daughter_id_1", "daughter_id_2", "generation",
                                               "parent_ar", "daughter_ar_1", "daughter_ar_2")}
        hw = f["histograms"]["work"][...]
        counts = f["histograms"]["counts"][...]
        edges = f["histograms"]["edges"][...]
    start = np.where(hw <= 0)[0][-1]
    W_end = float(hw[-1])
    born = {}  # id -> (ar, generation, W born)
    for k in range(len(e["work"])):
        for d, ar in (("daughter_id_1", "daughter_ar_1"), ("daughter_id_2", "daughter_ar_2")):
            born[int(e[d][k])] = (float(e[ar][k]), int(e["generation"][k]), float(e["work"][k]))
    died = {int(e["parent_id"][k]): float(e["work"][k]) for k in range(len(e["work"]))}
    records = []  # (ar, generation, W born, W died, weight)
    broken_originals = np.zeros(len(edges) - 1)
    for k in range(len(e["work"])):
        pid = int(e["parent_id"][k])
        if pid not in born:  # an original
            c = np.searchsorted(edges, e["parent_ar"][k], side="right") - 1
            if 0 <= c < len(broken_originals):
                broken_originals[c] += 1
            records.append((float(e["parent_ar"][k]), 0, 0.0, float(e["work"][k]), 1.0))
    for c in range(len(edges) - 1):  # originals that never broke: alive to the end
        n = counts[start, c] - broken_originals[c]
        if n > 0:
            records.append((0.5 * (edges[c] + edges[c + 1]), 0, 0.0, None, float(n)))
    for pid, (ar, g, wb) in born.items():
        records.append((ar, g, wb, died.get(pid), 1.0))
    return records, W_end, float(e["work"][0]) if len(e["work"]) else 0.0


def binned_rate(records, select, coord, bins, W_end):
    """Events and exposure per bin of `coord` ("work" or "age"), over the records `select` keeps."""
    events = np.zeros(len(bins) - 1)
    exposure = np.zeros(len(bins) - 1)
    for ar, g, wb, wd, n in records:
        if not select(ar, g):
            continue
        end = W_end if wd is None else wd
        a, b = (wb, end) if coord == "work" else (0.0, end - wb)
        exposure += n * np.clip(np.minimum(b, bins[1:]) - np.maximum(a, bins[:-1]), 0, None)
        if wd is not None:
            j = np.searchsorted(bins, b, side="right") - 1
            if 0 <= j < len(events):
                events[j] += n
    return events, exposure


def slope(events, exposure, centres):
    """Exponent of rate ∝ x^p by least squares on log rate, weighted by events (a diagnostic)."""
    ok = (events > 0) & (exposure > 0)
    if ok.sum() < 3:
        return None
    x, y, w = np.log(centres[ok]), np.log(events[ok] / exposure[ok]), events[ok]
    A = np.vstack([np.ones_like(x), x]).T * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(A, y * np.sqrt(w), rcond=None)
    return float(coef[1])


MATURE_AGE = 1e-3  # W since birth (about a third of a revolution at any cell size) past the re-breaks


def rate_by_class(records, select, W_end, age_min=0.0):
    """Events and exposure per integer AR class over the whole run, counting each particle from
    age_min after its birth on, and the c of rate ∝ exp(c AR) by least squares on ln rate
    weighted by events (a diagnostic)."""
    ev, ex = {}, {}
    for ar, g, wb, wd, n in records:
        if not select(ar, g):
            continue
        k = int(np.floor(ar + 0.5))
        end = W_end if wd is None else wd
        ex[k] = ex.get(k, 0.0) + n * max(0.0, end - wb - age_min)
        if wd is not None and wd - wb >= age_min:
            ev[k] = ev.get(k, 0.0) + n
    classes = sorted(k for k in ex if ex[k] > 0)
    x = np.array([k for k in classes if ev.get(k, 0) > 0], dtype=float)
    c = None
    if len(x) >= 3:
        y = np.log([ev[k] / ex[k] for k in x.astype(int)])
        w = np.sqrt([ev[k] for k in x.astype(int)])
        coef, *_ = np.linalg.lstsq(np.vstack([np.ones_like(x), x]).T * w[:, None], y * w, rcond=None)
        c = float(coef[1])
    return {"classes": classes, "events": [ev.get(k, 0.0) for k in classes], "exposure": [ex[k] for k in classes], "c": c}


def anatomy(dem, lo, hi):
    records, W_end, _ = lifetimes(dem)
    inside = lambda ar: lo - 0.5 <= ar < hi + 0.5  # noqa: E731
    bins = np.geomspace(W_end / 300, W_end, 16)
    bins = np.concatenate([[0.0], bins])
    centres = np.sqrt(bins[1:] * np.maximum(bins[:-1], bins[1] / 10))
    groups = {
        "originals": lambda ar, g: g == 0 and inside(ar),
        "daughters": lambda ar, g: g >= 1 and inside(ar),
        "all": lambda ar, g: inside(ar),
    }
    out = {"W_end": W_end, "classes": [lo, hi], "bins": bins.tolist(), "groups": {}}
    for name, sel in groups.items():
        ev, ex = binned_rate(records, sel, "work", bins, W_end)
        out["groups"][name] = {"events": ev.tolist(), "exposure": ex.tolist(), "slope_in_W": slope(ev, ex, centres),
                               "rate": float(ev.sum() / ex.sum()) if ex.sum() > 0 else None}
    ev, ex = binned_rate(records, groups["daughters"], "age", bins, W_end)
    out["daughters_by_age"] = {"events": ev.tolist(), "exposure": ex.tolist(), "slope_in_age": slope(ev, ex, centres)}
    all_ev = [r for r in records if r[3] is not None]
    burst_edge = 0.01 * W_end
    n_burst = sum(1 for r in all_ev if r[3] <= burst_edge)
    ev, ex = binned_rate(records, lambda ar, g: True, "work", np.array([0, burst_edge, W_end]), W_end)
    out["burst"] = {"fraction_of_events_in_first_1pc_of_W": n_burst / max(len(all_ev), 1),
                    "rate_first_1pc_over_rest": float((ev[0] / ex[0]) / (ev[1] / ex[1])) if ex[0] > 0 and ev[1] > 0 else None}
    out["centres"] = centres.tolist()
    out["by_class"] = {"originals": rate_by_class(records, lambda ar, g: g == 0, W_end),
                       "daughters_mature": rate_by_class(records, lambda ar, g: g >= 1, W_end, MATURE_AGE),
                       "daughters_young": rate_by_class(records, lambda ar, g: g >= 1, W_end),
                       "mature_age": MATURE_AGE}
    return out


def daughters_by_parent(dem, lo, hi):
    """Fig. 20: the daughter/parent length fraction (both daughters) per integer parent class,
    with each class's sd and its standard error, against the pooled sd."""
    with h5py.File(dem, "r") as f:
        par, cut = f["events"]["parent_ar"][...], f["events"]["cut_fraction"][...]
    out = {"classes": [], "pooled_sd": float(np.std(np.concatenate([cut, 1 - cut]))) if len(cut) else None}
    for k in range(int(lo), int(hi) + 1):
        m = (par >= k - 0.5) & (par < k + 0.5)
        y = np.concatenate([cut[m], 1 - cut[m]])
        n = int(m.sum())
        if n >= 5:
            sd = float(np.std(y))
            out["classes"].append({"parent_ar": k, "events": n, "sd": sd, "sd_se": sd / np.sqrt(2 * n),
                                   "histogram": np.histogram(y, bins=np.linspace(0, 1, 12))[0].tolist()})
    sds = [c["sd"] for c in out["classes"]]
    ses = [c["sd_se"] for c in out["classes"]]
    if len(sds) >= 2:  # chi-square of the classes' sd about their weighted mean: ~ dof if one law
        w = 1 / np.square(ses)
        mean = float(np.sum(w * sds) / np.sum(w))
        out["sd_weighted_mean"] = mean
        out["chi2"] = float(np.sum(w * np.square(np.array(sds) - mean)))
        out["dof"] = len(sds) - 1
    return out


def particle_stress(dem, records_W_end=None):
    """Fig. 18b's dotted curve: the mean (and upper tail) of the particles' largest stress over
    σ_Y against W, from /particle_stress (needle-dem with breakage.stress_every), and the break
    rate per particle in the same W windows: does the rate follow the stress?"""
    with h5py.File(dem, "r") as f:
        if "particle_stress" not in f:
            return None
        g = f["particle_stress"]
        W, mean, n = g["work"][...], g["mean_ratio"][...], g["n_particles"][...]
        counts, edges = g["counts"][...], g["edges"][...]
        ew = f["events"]["work"][...]
    centres = 0.5 * (edges[1:] + edges[:-1])
    above_09 = counts[:, centres >= 0.9].sum(axis=1) / np.maximum(n, 1)
    # Break rate per particle per unit W between consecutive records (all classes).
    rate = []
    for k in range(1, len(W)):
        dW = W[k] - W[k - 1]
        events = np.sum((ew > W[k - 1]) & (ew <= W[k]))
        rate.append(events / (0.5 * (n[k] + n[k - 1]) * dW) if dW > 0 else np.nan)
    # The rate's exponent in the mean stress, over windows of 10 records (one holds few breaks).
    k = 10
    mm = np.array([mean[1:][i:i + k].mean() for i in range(0, len(rate) - k + 1, k)])
    rr = np.array([np.nanmean(rate[i:i + k]) for i in range(0, len(rate) - k + 1, k)])
    ok = (rr > 0) & (mm > 0)
    exponent = float(np.polyfit(np.log(mm[ok]), np.log(rr[ok]), 1)[0]) if ok.sum() >= 3 else None
    return {"work": W.tolist(), "mean_ratio": mean.tolist(), "share_above_0.9": above_09.tolist(),
            "rate_between_records": rate, "rate_exponent_in_mean_stress": exponent}


def fines(dem):
    """Fig. 10: the capping losses as a fraction of the initial mass against W."""
    with h5py.File(dem, "r") as f:
        if "fines" not in f:
            return None
        return {"work": f["fines"]["work"][...].tolist(), "mass_fraction": f["fines"]["mass_fraction"][...].tolist()}


def figure_daughters_fines(runs, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    d = runs[0]["daughters_by_parent"]
    edges = np.linspace(0, 1, 12)
    centres = 0.5 * (edges[1:] + edges[:-1])
    for c in d["classes"]:
        h = np.array(c["histogram"], dtype=float)
        axes[0].plot(centres, h / (h.sum() * np.diff(edges)), "o-", ms=3, label=f"parent AR {c['parent_ar']} ({c['events']})")
    x = np.linspace(0, 1, 200)
    g = runs[0]["daughters"]
    axes[0].plot(x, np.exp(-0.5 * ((x - 0.5) / 0.11) ** 2) / (0.11 * np.sqrt(2 * np.pi)), "k--", label="paper: 0.5, sd 0.11")
    axes[0].plot(x, np.exp(-0.5 * ((x - g["mean"]) / g["sd"]) ** 2) / (g["sd"] * np.sqrt(2 * np.pi)), "k-",
                 label=f"ours: {g['mean']:.3f}, sd {g['sd']:.3f}")
    axes[0].set_xlabel("daughter length / parent length (both daughters)")
    axes[0].set_ylabel("probability density")
    axes[0].set_title("Fig. 20: daughters by parent class (first run)")
    axes[0].legend(fontsize=7)
    for k, r in enumerate(runs):
        fn = r.get("fines")
        if fn:
            axes[1].plot(fn["work"], 100 * np.array(fn["mass_fraction"]), "-", label=f"run {k + 1}")
    axes[1].set_xlabel("W since breakage began")
    axes[1].set_ylabel("fines: capping losses, % of the initial mass")
    axes[1].set_title("Fig. 10: fines against W")
    axes[1].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_stress(ps, path, title):
    """Fig. 18b's dotted curve, and the break rate against the mean stress."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    W = np.array(ps["work"])
    axes[0].plot(W, ps["mean_ratio"], "b:", lw=2, label="mean σ_p/σ_Y")
    axes[0].plot(W, ps["share_above_0.9"], "r-", lw=1, label="share of particles above 0.9 σ_Y")
    axes[0].set_xlabel("W since breakage began")
    axes[0].set_ylabel("σ_p/σ_Y (largest tensile stress over a particle's planes)")
    axes[0].set_title("Fig. 18b's dotted curve")
    axes[0].legend(fontsize=8)
    # Rate against the mean stress, in windows of 10 records (one record has few breaks).
    m, r = np.array(ps["mean_ratio"][1:]), np.array(ps["rate_between_records"])
    k = 10
    mm = [m[i:i + k].mean() for i in range(0, len(m) - k + 1, k)]
    rr = [np.nanmean(r[i:i + k]) for i in range(0, len(r) - k + 1, k)]
    axes[1].loglog(mm, rr, "o-")
    axes[1].set_xlabel("mean σ_p/σ_Y")
    axes[1].set_ylabel("breaks per particle per unit W")
    axes[1].set_title("the break rate against the bed's mean stress")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_methods(cells, fits, path, title):
    fig, axes = plt.subplots(1, len(READINGS), figsize=(13, 4))
    for ax, r in zip(axes, READINGS):
        c, f = cells[r], fits[r]
        for ar in sorted(set(c["parent_ar"])):
            m = c["parent_ar"] == ar
            ax.plot(c["work"][m], c["S"][m] * np.exp(-f["c"] * ar), ".", ms=4, label=f"AR {ar:g}")
        W = np.linspace(max(c["work"].min(), 1e-9), c["work"].max(), 200)
        if f.get("converged", True):
            ax.plot(W, f["A"] * W ** f["p"], "k-", label=f"power fit {f['A']:.3g} W^{f['p']:.2f}, c {f['c']:.2f}")
        else:
            ax.plot([], [], " ", label=f"power fit: none (needle-extract flags it), c {f['c']:.2f}")
        col = f["collapse"]
        ax.plot(W, col["A"] * W ** col["p"], "k--", label=f"ln-S fit {col['A']:.3g} W^{col['p']:.2f}")
        ax.set_xlabel("W = ω t σ_lid/σ_Y")
        ax.set_ylabel("S_i exp(-c AR_i)")
        ax.set_title(f"Eq. 12, reading: {r}")
        ax.set_yscale("symlog", linthresh=1e-3 * max(1e-30, np.nanmax(np.abs(c["S"] * np.exp(-f["c"] * c["parent_ar"])))))
        ax.legend(fontsize=7)
    fig.suptitle(title + ": the paper's method (Fig. 18b) under three readings of Eq. 12")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_anatomy(a, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    c = np.array(a["centres"])
    for name, g in a["groups"].items():
        ev, ex = np.array(g["events"]), np.array(g["exposure"])
        ok = (ev > 0) & (ex > 0)
        axes[0].errorbar(c[ok], ev[ok] / ex[ok], yerr=np.sqrt(ev[ok]) / ex[ok], fmt="o-", ms=3, label=f"{name} (slope {g['slope_in_W']:.2f})"
                         if g["slope_in_W"] is not None else name)
    d = a["daughters_by_age"]
    ev, ex = np.array(d["events"]), np.array(d["exposure"])
    ok = (ev > 0) & (ex > 0)
    axes[1].errorbar(c[ok], ev[ok] / ex[ok], yerr=np.sqrt(ev[ok]) / ex[ok], fmt="s-", ms=3, label="daughters, by age")
    g = a["groups"]["originals"]
    ev, ex = np.array(g["events"]), np.array(g["exposure"])
    ok = (ev > 0) & (ex > 0)
    axes[1].errorbar(c[ok], ev[ok] / ex[ok], yerr=np.sqrt(ev[ok]) / ex[ok], fmt="o-", ms=3, label="originals (age = W)")
    lo, hi = a["classes"]
    axes[0].set_xlabel("W since breakage began")
    axes[1].set_xlabel("work since the particle's birth")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel(f"breaks per particle per unit W, AR {lo:g}-{hi:g}")
        ax.legend(fontsize=8)
    fig.suptitle(title + ": the rate by generation and by age")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def study(exe, dem):
    """The three readings and the likelihood fit of one dem.h5, and its anatomy."""
    fits, cells = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in READINGS:
            k, c = extract(exe, dem, r, tmp)
            fits[r] = k["rate"]["fit"]["paper_method"]
            cells[r] = c
    ml = {n: k["rate"][n] for n in ("A", "p", "c")}
    ml.update({n + "_se": k["rate"]["standard_errors"].get(n) for n in ("A", "p", "c")})
    ml["events"] = k["rate"]["fit"]["events"]
    d = k["daughters"]
    daughters = {"mean": d["mean"], "sd": d["sd"], "mean_se": d["standard_errors"]["mean"], "sd_se": d["standard_errors"]["sd"]}
    return {"dem": str(dem), "likelihood": ml, "daughters": daughters, "paper_method": fits, "anatomy": anatomy(dem, 6, 10),
            "daughters_by_parent": daughters_by_parent(dem, 6, 10), "fines": fines(dem),
            "particle_stress": particle_stress(dem)}, cells


def spread(runs, get):
    """Mean and sample sd over the runs where one number exists (sd None for one such run), and
    the per-run values with None where a run has none (a fit that failed)."""
    v = np.array([get(r) for r in runs], dtype=float)
    ok = v[np.isfinite(v)]
    mean = float(ok.mean()) if len(ok) else None
    return mean, (float(ok.std(ddof=1)) if len(ok) > 1 else None), [float(x) if np.isfinite(x) else None for x in v]


def power_fit(fit, key):
    """A or p of the paper method's power fit, NaN where needle-extract flags it as no fit."""
    return fit[key] if fit.get("converged", True) and fit[key] is not None else np.nan


def summary_rows(runs):
    """(label, mean, sd, per-run values) of what the verdicts rest on."""
    get = {
        "likelihood p": lambda r: r["likelihood"]["p"], "likelihood c": lambda r: r["likelihood"]["c"],
        "likelihood A": lambda r: r["likelihood"]["A"],
        "daughter mean": lambda r: r["daughters"]["mean"], "daughter sd": lambda r: r["daughters"]["sd"],
    }
    for rd in READINGS:
        get[f"paper method ({rd}) p, power fit"] = lambda r, rd=rd: power_fit(r["paper_method"][rd], "p")
        get[f"paper method ({rd}) p, ln-S fit"] = lambda r, rd=rd: r["paper_method"][rd]["collapse"]["p"]
        get[f"paper method ({rd}) c"] = lambda r, rd=rd: r["paper_method"][rd]["c"]
    get["originals' rate, slope in W"] = lambda r: r["anatomy"]["groups"]["originals"]["slope_in_W"] or np.nan
    get["daughters' rate, slope in age"] = lambda r: r["anatomy"]["daughters_by_age"]["slope_in_age"] or np.nan
    get["daughters' rate / originals' rate"] = lambda r: (r["anatomy"]["groups"]["daughters"]["rate"] or np.nan) / (
        r["anatomy"]["groups"]["originals"]["rate"] or np.nan)
    get["c among originals (rate by class)"] = lambda r: r["anatomy"]["by_class"]["originals"]["c"] or np.nan
    get["c among daughters past age 1e-3"] = lambda r: r["anatomy"]["by_class"]["daughters_mature"]["c"] or np.nan
    get["breaks in the first 1 % of W"] = lambda r: r["anatomy"]["burst"]["fraction_of_events_in_first_1pc_of_W"]
    return [(name,) + spread(runs, f) for name, f in get.items()]


def markdown(result, stem, title):
    first = result["runs"][0]
    ml, fits, a = first["likelihood"], first["paper_method"], first["anatomy"]
    fmt = lambda v: "–" if v is None or v != v else f"{v:.3g}"  # noqa: E731
    lines = [f"# Kernels of {title}: the likelihood fit, the paper's method, and the rate's anatomy", "",
             f"`{result['command']}`", "",
             "S = A W^p exp(c AR) per unit W (W = ω t σ_lid/σ_Y, ω in rad/s). The paper: A 0.055, p 0.5, c 0.5; "
             "daughters 0.5, sd 0.11.", ""]
    if len(result["runs"]) > 1:
        lines += [f"## Over {len(result['runs'])} runs (mean ± sd between runs)", "", "| quantity | mean ± sd | runs |", "|---|---|---|"]
        for name, m, sd, v in result["summary"]:
            lines.append(f"| {name} | {fmt(m)} ± {fmt(sd)} | {', '.join(fmt(x) for x in v)} |")
        lines += ["", f"## The first run (`{first['dem']}`)", ""]
    lines += ["| method | A | p | c | cells (S > 0) |", "|---|---|---|---|---|",
              f"| likelihood (needle-extract, all classes, {ml['events']} events) | {fmt(ml['A'])} ± {fmt(ml['A_se'])} | "
              f"{fmt(ml['p'])} ± {fmt(ml['p_se'])} | {fmt(ml['c'])} ± {fmt(ml['c_se'])} | |"]
    no_fit = []
    for r in READINGS:
        f = fits[r]
        power = (f"{fmt(f['A'])} ± {fmt(f['A_se'])} | {fmt(f['p'])} ± {fmt(f['p_se'])}" if f.get("converged", True)
                 else "no fit¹ | no fit¹")
        if not f.get("converged", True):
            no_fit.append(f"¹ reading `{r}`: " + "; ".join(x for x in f.get("flags", []) if "power-law" in x) + ".")
        lines.append(f"| paper's method, reading `{r}` (AR 6-10) | {power} | "
                     f"{fmt(f['c'])} ± {fmt(f['c_se'])} | {f['cells']} ({f['positive_cells']}) |")
    if no_fit:
        lines += [""] + no_fit
    d = first["daughters"]
    lines += ["", f"Daughters (truncated Gaussian, maximum likelihood): mean {fmt(d['mean'])} ± {fmt(d['mean_se'])}, "
              f"sd {fmt(d['sd'])} ± {fmt(d['sd_se'])}.", "", f"![methods]({stem}-methods.svg)", "",
              "### The rate's anatomy (classes AR 6-10)", "",
              "| group | events | breaks per particle per unit W | slope of the rate in W |", "|---|---|---|---|"]
    g = a["groups"]
    for name in ("originals", "daughters", "all"):
        lines.append(f"| {name} | {int(sum(g[name]['events']))} | {fmt(g[name]['rate'])} | {fmt(g[name]['slope_in_W'])} |")
    b = a["burst"]
    lines += ["", f"Daughters by age (work since birth): the rate falls as age^{fmt(a['daughters_by_age']['slope_in_age'])}. "
              f"Burst: {100 * b['fraction_of_events_in_first_1pc_of_W']:.1f} % of all breaks fall in the first 1 % of the "
              f"run's W, at {fmt(b['rate_first_1pc_over_rest'])} times the later rate (all classes).", "",
              f"![anatomy]({stem}-anatomy.svg)", ""]
    if result.get("in_sample"):
        lines += ["### The in-sample PBM against the DEM (Fig. 21a)", "",
                  "Each run's PBM carries that run's own kernels over its histogram times; the largest distances to its DEM:", "",
                  "| report | times | total variation | W1 (AR units) | mean AR |", "|---|---|---|---|---|"]
        lines += [f"| `{r['report']}` | {r['rows']} | {r['max_total_variation']:.3f} | {r['max_wasserstein1']:.3f} | "
                  f"{r['max_mean_ar_difference']:.3f} |" for r in result["in_sample"]["per_run"]]
        lines.append("")
    dp = first["daughters_by_parent"]
    lines += ["### Daughters by parent class (Fig. 20) and fines (Fig. 10)", "",
              "| parent AR | events | sd of the fraction |", "|---|---|---|"]
    lines += [f"| {c['parent_ar']} | {c['events']} | {c['sd']:.3f} ± {c['sd_se']:.3f} |" for c in dp["classes"]]
    if "chi2" in dp:
        lines += ["", f"One law for every parent class? The classes' sd about their weighted mean {dp['sd_weighted_mean']:.3f}: "
                  f"χ² = {dp['chi2']:.1f} on {dp['dof']} degrees of freedom."]
    fn = first.get("fines")
    if fn and fn["work"]:
        lines += ["", f"Fines at the end: {100 * fn['mass_fraction'][-1]:.2f} % of the initial mass at W = {fn['work'][-1]:.3g}."]
    lines += ["", f"![daughters and fines]({stem}-daughters-fines.svg)", ""]
    ps = first.get("particle_stress")
    if ps:
        W, mr = ps["work"], ps["mean_ratio"]
        q = max(1, len(W) // 10)
        lines += ["### The particles' stress (Fig. 18b's dotted curve)", "",
                  f"Mean σ_p/σ_Y {mr[0]:.3f} at W = {W[0]:.2g}, {np.mean(mr[:q]):.3f} over the first tenth of the run, "
                  f"{np.mean(mr[-q:]):.3f} over the last; particles above 0.9 σ_Y: {100 * np.mean(ps['share_above_0.9'][:q]):.2f} % "
                  f"then {100 * np.mean(ps['share_above_0.9'][-q:]):.2f} %. The break rate per particle goes as the mean "
                  f"stress to the power {fmt(ps['rate_exponent_in_mean_stress'])} (windows of 10 records).", "",
                  f"![stress]({stem}-stress.svg)", ""]
    bc = a["by_class"]
    lines += ["### The rate by class (whole run; daughters counted from age 1e-3 on)", "",
              "| AR class | originals: breaks / particle-W | daughters past age 1e-3 | all daughters |", "|---|---|---|---|"]
    for k in sorted(set(bc["originals"]["classes"]) | set(bc["daughters_mature"]["classes"])):
        def cell(t):
            if k not in t["classes"]:
                return "–"
            i = t["classes"].index(k)
            e, x = t["events"][i], t["exposure"][i]
            return f"{e / x:.3g} ({int(e)})" if x > 0 else "–"
        lines.append(f"| {k} | {cell(bc['originals'])} | {cell(bc['daughters_mature'])} | {cell(bc['daughters_young'])} |")
    lines += ["", f"c from these: originals {fmt(bc['originals']['c'])}, daughters past age 1e-3 {fmt(bc['daughters_mature']['c'])}, "
              f"all daughters {fmt(bc['daughters_young']['c'])}.", ""]
    return "\n".join(lines)


def in_sample(report):
    """Fig. 21a: the largest distances between a run's DEM histograms and its in-sample PBM."""
    d = json.loads(pathlib.Path(report).read_text())["distances"]["all"]
    return {"report": report, "rows": len(d),
            "max_total_variation": max(r["total_variation"] for r in d),
            "max_wasserstein1": max(r["wasserstein1"] for r in d),
            "max_mean_ar_difference": max(abs(r["dem_mean_ar"] - r["pbm_mean_ar"]) for r in d)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--dem", required=True, action="append", help="dem.h5; repeat for seeds (the figures show the first)")
    ap.add_argument("--name", required=True, help="stem of the results files")
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--title", default=None)
    ap.add_argument("--report", action="append", default=[],
                    help="report/summary.json of a run's pipeline (needle-report), in the order of --dem: its DEM-PBM "
                         "distances are kept")
    ap.add_argument("--variant", action="store_true",
                    help="a variant of a study (e.g. another break-test interval): docs/paper-comparison.md leaves it out")
    args = ap.parse_args()
    if len(args.report) > len(args.dem):
        ap.error(f"{len(args.report)} --report for {len(args.dem)} --dem (at most one each, in order)")
    exe = str(pathlib.Path(args.build) / "coupling" / "needle-extract")
    title = args.title or args.name
    out = pathlib.Path(args.out)
    runs, first_cells = [], None
    for dem in args.dem:
        run, cells = study(exe, dem)
        runs.append(run)
        first_cells = first_cells or cells
    stem = f"paper-kernels-{args.name}"
    figure_methods(first_cells, runs[0]["paper_method"], out / f"{stem}-methods.svg", title)
    figure_anatomy(runs[0]["anatomy"], out / f"{stem}-anatomy.svg", title)
    figure_daughters_fines(runs, out / f"{stem}-daughters-fines.svg", title)
    if runs[0].get("particle_stress"):
        figure_stress(runs[0]["particle_stress"], out / f"{stem}-stress.svg", title)
    result = dict(runs[0])
    result.update({"role": "variant" if args.variant else "study", "runs": runs, "summary": summary_rows(runs), "paper": PAPER, "title": title,
                   "command": "/usr/bin/python3 " + shlex.join(sys.argv)})
    if args.report:  # Fig. 21a: the in-sample PBM against the DEM it was fitted to, per run
        result["in_sample"] = {"per_run": [in_sample(r) for r in args.report]}
    for k in ("A", "p", "c"):  # the spread between runs, for the paper-comparison page
        result["likelihood"][k + "_runs"] = [r["likelihood"][k] for r in runs]
    (out / f"{stem}.json").write_text(json.dumps(result, indent=1) + "\n")
    text = markdown(result, stem, title)
    (out / f"{stem}.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
