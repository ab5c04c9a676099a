#!/usr/bin/python3
"""Write docs/paper-comparison.md: every quantitative claim of the paper against our numbers.

The paper is Kumar, Ketterhagen, Sarkar, Curtis, Wassgren, Chem. Eng. Sci.: X 3 (2019) 100027.
Each claim (Figs. 3, 5-7, 9-21, Tables 1, 4, 5) is one entry of CLAIMS below: where it is in the
paper, the claim in a few words, the paper's value (typed in here from the paper's text) and a
small function that reads our number from a committed file (bench/results/*.json or the Markdown
tables of bench/results/*.md; the scene files for the tables of parameters). Nothing of ours is
typed in: a file or key that is missing or unreadable gives "not yet reproduced", never a crash.
The kernel claims (Figs. 9c, 18, 20) get one row per bench/results/paper-kernels-*.json present and,
while there is no paper-kernels-default.json, one from the latest default-scene run in HISTORY.md.

    /usr/bin/python3 bench/paper/paper_comparison.py --results bench/results --out docs/paper-comparison.md

Standard library only.
"""
import argparse
import json
import math
import os
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
COMMAND = "/usr/bin/python3 bench/paper/paper_comparison.py --results bench/results --out docs/paper-comparison.md"
VERDICTS = ("agrees", "partly", "disagrees", "not yet reproduced")
K = 2.0  # agrees: within K spreads (seed sd, or the fit's standard error)
REL = 0.10  # agrees, where there is no spread: within 10 % of the paper's value


# ---------------------------------------------------------------- reading files

class Missing(Exception):
    """A results file, table or key that is not there (the row becomes "not yet reproduced")."""


def read_json(path):
    if not path.is_file():
        raise Missing(f"no {path.name}")
    return json.loads(path.read_text(encoding="utf-8"))


def md_tables(path):
    """Every pipe table of a Markdown file: a list of (header cells, rows of cells)."""
    if not path.is_file():
        raise Missing(f"no {path.name}")
    tables, block = [], []
    for line in path.read_text(encoding="utf-8").splitlines() + [""]:
        if line.strip().startswith("|"):
            block.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif block:
            if len(block) >= 2 and set("".join(block[1])) <= set("-: "):
                tables.append((block[0], block[2:]))
            block = []
    return tables


def md_table(path, first_header, needs=()):
    """The first table of the file whose first header cell is first_header and holding columns `needs`."""
    for head, rows in md_tables(path):
        if head and head[0] == first_header and all(n in head for n in needs):
            return [dict(zip(head, r)) for r in rows]
    raise Missing(f"no table '{first_header}' in {path.name}")


NUMBER = r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"


def num(text):
    """The first number in a cell ('886 ± 238' gives 886.0; a Unicode minus counts)."""
    m = re.search(NUMBER, (text or "").replace("−", "-"))
    if not m:
        raise Missing(f"no number in '{text}'")
    return float(m.group(0))


def mean_sd(text):
    """'886 ± 238' as (886.0, 238.0)."""
    m = re.match(rf"\s*({NUMBER})\s*±\s*({NUMBER})", (text or "").replace("−", "-"))
    if not m:
        raise Missing(f"no 'mean ± sd' in '{text}'")
    return float(m.group(1)), float(m.group(2))


# ---------------------------------------------------------------- verdicts and formatting

def g(x, digits=3):
    """x to `digits` significant figures, without an exponent between 1e-4 and 1e7."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if x == 0 or not 1e-4 <= abs(x) < 1e7:
        return f"{x:.{digits}g}"
    d = digits - 1 - math.floor(math.log10(abs(x)))
    text = f"{round(x, d):.{max(d, 0)}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def pm(x, s, what="", digits=3):
    spread = f" ± {g(s, 2)}" if s is not None else ""
    return f"{g(x, digits)}{spread}" + (f" ({what})" if what else "")


def half_unit(paper):
    """Half a unit of the last digit the paper prints (0.11: 0.005; 1025: 0.5), typed here as printed."""
    text = repr(float(paper))
    decimals = 0 if text.endswith(".0") or "e" in text else len(text.split(".")[1])
    return 0.5 * 10.0 ** -decimals


def compare(ours, paper, spread=None):
    """agrees within K spreads plus the paper's rounding (or REL of its value where there is no spread)."""
    if spread is not None and spread > 0:
        return "agrees" if abs(ours - paper) <= K * spread + half_unit(paper) else "disagrees"
    return "agrees" if abs(ours - paper) <= REL * abs(paper) else "disagrees"


def row(ours, verdict, link, why=""):
    return {"ours": ours, "verdict": verdict, "link": link, "why": why}


def signed(gs, d=3):
    """A difference and its sd from the seeds, signed."""
    return f"{gs[0]:+.{d}f}" + (f" ± {gs[1]:.{d}f}" if gs[1] is not None else "")


def stats(values):
    n = len(values)
    m = sum(values) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1)) if n > 1 else None
    return m, sd


# ---------------------------------------------------------------- scenes (Tables 1, 4)

def scene(name):
    return ROOT / "data" / "scenes" / name


def material(s, name):
    return next(m for m in s["materials"] if m["name"] == name)


def interaction(s, a, b):
    return next(i for i in s["interactions"] if sorted(i["between"]) == sorted([a, b]))


def walls(s, kind, inside=True):
    return [w for w in s["walls"] if w["type"] == kind and w.get("inside", True) == inside]


def blade_height(s):
    """Height of the impeller mesh: the z range of its ASCII STL's vertices."""
    w = next(w for w in s["walls"] if w.get("role") == "impeller")
    stl = (ROOT / "data" / "scenes" / w["stl"]).resolve()
    z = [float(v.split()[3]) for v in stl.read_text().splitlines() if v.strip().startswith("vertex")]
    return max(z) - min(z)


def particle(s):
    p = s["particles"][0]
    return p, material(s, p["material"])


def boundary(s, key):
    vals = {material(s, w["material"])[key] for w in s["walls"]}
    return vals.pop() if len(vals) == 1 else None


def wall_pair(s, ws, key):
    p, _ = particle(s)
    vals = {interaction(s, p["material"], w["material"])[key] for w in ws}
    return vals.pop() if len(vals) == 1 else None


def ar_of(s):
    ar = particle(s)[0]["aspect_ratio"]
    return ar if isinstance(ar, (int, float)) else None


COMMON = [  # (name, getter) shared by Tables 1 and 4
    ("AR", ar_of),
    ("D", lambda s: 2 * particle(s)[0]["radius"]),
    ("L", lambda s: 2 * particle(s)[0]["radius"] * ar_of(s) if ar_of(s) else None),
    ("ρ_p", lambda s: particle(s)[1]["density"]),
    ("D_c", lambda s: 2 * walls(s, "cylinder")[0]["radius"]),
    ("E_p", lambda s: particle(s)[1]["young"]),
    ("ν_p", lambda s: particle(s)[1]["poisson"]),
    ("E_b", lambda s: boundary(s, "young")),
    ("ν_b", lambda s: boundary(s, "poisson")),
    ("μ_pp", lambda s: interaction(s, particle(s)[0]["material"], particle(s)[0]["material"])["friction"]),
    ("μ_pc", lambda s: wall_pair(s, walls(s, "cylinder"), "friction")),
    ("μ_pf", lambda s: wall_pair(s, walls(s, "plane"), "friction")),
    ("ε_pp", lambda s: interaction(s, particle(s)[0]["material"], particle(s)[0]["material"])["restitution"]),
    ("ε_pb", lambda s: wall_pair(s, s["walls"], "restitution")),
    ("σ_Y", lambda s: particle(s)[1]["tensile_strength"]),
]
GETTERS = dict(COMMON)
GETTERS.update({
    "B": blade_height,
    "D_shaft": lambda s: 2 * walls(s, "cylinder", inside=False)[0]["radius"],
    "μ_pi": lambda s: wall_pair(s, [w for w in s["walls"] if w.get("role") == "impeller"], "friction"),
    "N_p": lambda s: particle(s)[0]["count"],
})

TABLE1 = {"L": 80e-3, "D": 10e-3, "AR": 8, "ρ_p": 1570, "D_c": 0.20, "E_p": 527.6e6, "ν_p": 0.30, "E_b": 1.0e9,
          "ν_b": 0.30, "μ_pp": 0.624, "μ_pc": 0.35, "μ_pf": 0.40, "ε_pp": 0.95, "ε_pb": 0.90, "σ_Y": 3.99e6}
TABLE4 = {"L": 20e-3, "D": 2e-3, "AR": 10, "ρ_p": 1384.3, "D_c": 0.20, "B": 25e-3, "D_shaft": 20e-3, "E_p": 1.0e6,
          "ν_p": 0.30, "E_b": 1.0e6, "ν_b": 0.30, "μ_pp": 0.11, "μ_pc": 0.171, "μ_pi": 0.16, "μ_pf": 0.45,
          "ε_pp": 0.6, "ε_pb": 0.6, "σ_Y": 5.0e5, "N_p": 16200}
GAUSSIAN_12_2 = {"mean": 12.0, "sd": 2.0}  # section 5.5: the kernels' initial AR distribution


def table_check(table, name, skip=()):
    """How many of a table's values the scene holds (to 1e-6 relative) and which it does not."""
    s = read_json(scene(name))
    bad, n = [], 0
    for key, want in table.items():
        if key in skip:
            continue
        n += 1
        try:
            have = GETTERS[key](s)
        except (KeyError, StopIteration, IndexError, TypeError, OSError, ValueError):
            have = None
        if have is None or abs(have - want) > 1e-6 * abs(want):
            bad.append(f"{key} {g(have)}")
    return n, bad, s


def table_row(table, name, skip=(), differs_why=""):
    n, bad, _ = table_check(table, name, skip)
    ours = f"{n - len(bad)} of {n} equal" + (f"; differ: {', '.join(bad)}" if bad else "")
    return row(ours, "agrees" if not bad else "partly", scene(name), "" if not bad else differs_why)


def table1(ctx):
    return table_row(TABLE1, "chalk-compression.json")


def table4_full(ctx):
    return table_row(TABLE4, "agitation-cell.json")


def table4_small(ctx):
    return table_row(TABLE4, "agitation-cell-small.json",
                     differs_why="the default scene is a half-size cell (the DEM rows below come from it)")


def table4_kernels(ctx):
    n, bad, s = table_check(TABLE4, "agitation-cell-kernels.json", skip=("L", "AR"))
    ar = particle(s)[0]["aspect_ratio"]
    dist = isinstance(ar, dict) and ar.get("form") == "gaussian"
    if not dist or any(abs(ar[k] - v) > 1e-9 for k, v in GAUSSIAN_12_2.items()):
        bad.append(f"AR {ar}")
    ours = f"{n - len(bad)} of {n} equal, AR Gaussian {g(ar.get('mean'))}/{g(ar.get('sd'))}" if dist else "AR not Gaussian"
    if bad:
        ours += f"; differ: {', '.join(bad)}"
    return row(ours, "agrees" if not bad else "partly", scene("agitation-cell-kernels.json"))


# ---------------------------------------------------------------- Fig. 3 (three-point bending)

def fig3(ctx):
    test = ROOT / "tests" / "dem" / "test_breakage.cpp"
    src = test.read_text(encoding="utf-8") if test.is_file() else ""
    if "bending moment and shear at every plane match beam theory" not in src:
        raise Missing("no three-point bending oracle in tests/dem/test_breakage.cpp")
    tol = re.search(r"//\s*(\d+(?:\.\d+)?) % of the largest moment", src)
    return row(f"M and V within {tol.group(1) if tol else '?'} % of beam theory at every plane (asserted by ctest)",
               "agrees", test)


# ---------------------------------------------------------------- Figs. 5-7 (chalk compression)

CHALK = "dem-chalk-compression.md"
CHALK_SAMPLING = "dem-chalk-plane-sampling.json"
BREAKABLE = ("2D", "D", "R", "R/2")


def chalk_loads(ctx):
    rows = md_table(ctx.results / CHALK, "spacing", needs=("70 mm",))
    return {r["spacing"]: r for r in rows}


def fig5a_unbreakable(ctx):
    loads = chalk_loads(ctx)
    u, _ = mean_sd(loads["unbreakable"]["70 mm"])
    b, _ = mean_sd(loads["R"]["70 mm"])
    ratio = u / b
    return row(f"unbreakable {g(u)} N against {g(b)} N at spacing R (70 mm): {g(ratio)}×",
               "agrees" if ratio > 2 else "disagrees", ctx.results / CHALK)


def fig5a_spacing(ctx):
    loads = chalk_loads(ctx)
    cols = [c for c in loads["R"] if c.endswith(" mm")]
    worst = None
    for c in cols:
        means = {s: mean_sd(loads[s][c]) for s in BREAKABLE if s in loads}
        hi, lo = max(means, key=lambda s: means[s][0]), min(means, key=lambda s: means[s][0])
        spread = means[hi][0] - means[lo][0]
        sd = sum(v[1] for v in means.values()) / len(means)
        if worst is None or spread / sd > worst[0]:
            worst = (spread / sd, c, spread, (hi, means[hi][0]), (lo, means[lo][0]))
    ratio, col, spread, hi, lo = worst
    ours = f"means of spacings 2D–R/2 span at most {g(ratio, 2)} seed sd ({g(spread)} N at {col})"
    why = "" if ratio <= K else (f"the load moves with the plane spacing by more than the seeds: at {col} "
                                 f"spacing {hi[0]} {g(hi[1])} N, {lo[0]} {g(lo[1])} N")
    return row(ours, "agrees" if ratio <= K else "disagrees", ctx.results / CHALK,
               "; ".join(w for w in (why, plane_sampling(ctx)) if w))


def plane_sampling(ctx):
    """Why the mean load still falls as the planes get finer, from bench/dem/chalk_plane_sampling.py:
    the seed-paired load gap to R/2, what each spacing reads of the stress, and how much of the gap
    R/2 planes with the strength raised to match close (all of it where what is left is within
    twice its standard error)."""
    path = ctx.results / CHALK_SAMPLING
    if not path.exists():
        return ""
    d = json.loads(path.read_text())
    load, read = d["load_70mm"], d["readings"]

    def paired(a, b):
        m, sd = stats([x - y for x, y in zip(a, b)])
        return m, sd / math.sqrt(len(a))

    def share(sp):
        left, se = paired(load[f"R/2 raised to {sp}"], load[sp])
        if abs(left) <= K * se:
            return f"all of {sp}'s"
        return f"{100 * (1 - left / paired(load['R/2'], load[sp])[0]):.0f} % of {sp}'s"  # of the plain R/2 gap
    gap, se = paired(load["R/2"], load["2D"])
    mid = ""
    if "2.1D" in load:  # nearly 2D, with the plane at mid-length that 2D lacks
        m, s = paired(load["2.1D"], load["2D"])
        mid = (f"; with a plane at mid-length, which 2D lacks, 2.1D planes read {g(stats(read['2.1D']['mean'])[0], 2)} "
               f"of it and carry {g(-m)} ± {g(s, 2)} N less than 2D, and the raised strength gives {share('2.1D')}")
    return (f"yet the mean load falls as the planes get finer, seed by seed (R/2 less 2D at 70 mm: "
            f"{g(gap)} ± {g(se, 2)} N): a stick is tested only at its planes, and 2D planes read "
            f"{g(stats(read['2D']['mean'])[0], 2)} of its largest stress, R/2 planes {g(stats(read['R/2']['mean'])[0], 2)}; "
            f"R/2 planes with the strength raised to match give {share('2D')} extra load, {share('D')} and {share('R')}"
            f"{mid} ([{path.with_suffix('.md').name}](../bench/results/{path.with_suffix('.md').name}))")


def fig5b(ctx):
    col = "distance of the mean distribution from R/2's"
    rows = {r["spacing"]: r for r in md_table(ctx.results / CHALK, "spacing", needs=(col,))}
    dist = {s: num(rows[s][col]) for s in BREAKABLE}
    hist = {r["spacing"]: r for r in md_table(ctx.results / CHALK, "spacing", needs=("mode",))}
    floor = 0.5 * sum(mean_sd(v)[1] for k, v in hist["R/2"].items() if re.match(r"\d\.\d-\d\.\d", k))
    ours = ", ".join(f"{s} {dist[s]:.2f}" for s in ("2D", "D", "R")) + f" from R/2's (one-sd floor {floor:.2f})"
    if dist["D"] <= floor:
        return row(ours, "agrees", ctx.results / CHALK)
    falling = dist["2D"] > dist["D"] > dist["R"]
    return row(ours, "partly" if falling else "disagrees", ctx.results / CHALK,
               "converges as the spacing shrinks, but not yet collapsed at D (cuts quantised by the plane positions)")


def fig6(ctx):
    m, sd = mean_sd(chalk_loads(ctx)["R"]["70 mm"])
    return row(pm(m, sd, "N, sd over seeds, spacing R"), compare(m, 1025, sd), ctx.results / CHALK,
               "lid speed not given by the paper (0.05 m/s assumed)")


def fig7(ctx):
    hist = {r["spacing"]: r for r in md_table(ctx.results / CHALK, "spacing", needs=("mode",))}
    mode = num(hist["R"]["mode"])
    ok = abs(mode - 0.5) <= 0.05 + 1e-9
    return row(f"mode in the bin {mode - 0.05:.1f}–{mode + 0.05:.1f} (spacing R, mean over the seeds)",
               "agrees" if ok else "disagrees", ctx.results / CHALK)


# ---------------------------------------------------------------- Figs. 10, 20 and section 3.2 (default scene)

def fines(ctx):
    """Fines after one revolution at the default scene's break-test interval k."""
    path = ctx.results / "dem-breakage-test-interval.md"
    k = str(read_json(scene("agitation-cell-small.json"))["breakage"]["test_every"])
    vals = [100 * num(r["fines"]) for r in md_table(path, "seed", needs=("fines", "k")) if r["k"] == k]
    if not vals:
        raise Missing(f"no k = {k} rows")
    ours = f"{min(vals):.2f}–{max(vals):.2f} % after 1 revolution ({len(vals)} seeds, default scene)"
    return row(ours, "agrees" if max(vals) < 3.0 else "disagrees", path)


def fig20_sd_seeds(ctx):
    path = ctx.results / "dem-timestep.json"
    d = read_json(path)
    vals = [r["daughter_sd"] for r in d["runs"] if r["fraction"] == d["recommended"]]
    if not vals:
        raise Missing("no runs at the recommended time step")
    m, sd = stats(vals)
    verdict = compare(m, 0.11, sd)
    sd_full = summary_row(ctx.results / "paper-kernels-full-gaussian.json", "daughter sd")
    there = (f"; the full-size 12/2 case gives {pm(sd_full[1], sd_full[2], f'sd over {len(sd_full[3])} seeds')} "
             "(paper-kernels-full-gaussian.md)") if sd_full and sd_full[2] is not None else ""
    return row(pm(m, sd, f"sd over {len(vals)} seeds, default scene"), verdict, path,
               "" if verdict == "agrees" else "wider on the half-size AR 10 scene" + there)


def planes_over(ctx):
    """Section 3.2 from bench/paper/planes_over.py: breaks with more than one separate place over
    strength (neighbouring planes, R apart, over strength together are one place)."""
    path = ctx.results / "paper-planes-over.json"
    runs = read_json(path)["runs"]
    pct = lambda s: f"{100 * s['share']:.1f} ± {100 * s['se']:.1f} %"  # noqa: E731
    text = "; ".join(f"{label}: {pct(r['several_places'])} at separate places, {pct(r['several_planes'])} at "
                     f"neighbouring planes ({r['breaks']} breaks)" for label, r in runs.items())
    ok = all(r["several_places"]["share"] - 2 * r["several_places"]["se"] < 0.01 for r in runs.values())
    return row(text, "agrees" if ok else "disagrees", path,
               "" if ok else "the load has more than one peak over strength on that share of the breaks")


# ---------------------------------------------------------------- Fig. 21b (the paper's kernels in our PBM)

FIG21B = "paper-fig21b.md"


def fig21b_rows(ctx):
    rows = md_table(ctx.results / FIG21B, "omega in W", needs=("a (fit)", "b (fit)", "W(750 s)"))
    by = {}
    for r in rows:
        by.setdefault("rpm" if r["omega in W"].startswith("rpm") else "rad/s", []).append(r)
    return by


def fig21b_param(col, paper, why):
    def ours(ctx):
        by = fig21b_rows(ctx)
        parts, ok = [], []
        for reading, rows in sorted(by.items()):
            vals = [num(r[col]) for r in rows]
            parts.append(f"{min(vals):.2f}–{max(vals):.2f} (ω {reading})")
            ok.append(any(abs(v - paper) <= REL * paper for v in vals))
        verdict = "agrees" if all(ok) else ("partly" if any(ok) else "disagrees")
        ours = ", ".join(parts) + "; the paper's kernels in needle-pbm"
        return row(ours, verdict, ctx.results / FIG21B, "" if verdict == "agrees" else why)
    return ours


def fig21b_trend(ctx):
    rows = [r for r in fig21b_rows(ctx).get("rad/s", []) if "shipped" in r["grid"]]
    if len(rows) < 2:
        raise Missing("fewer than two rad/s rows on the shipped grid")
    rows.sort(key=lambda r: num(r["W(750 s)"]))
    lo, hi = rows[0], rows[-1]
    ch = {k: num(hi[k]) / num(lo[k]) - 1 for k in ("mean AR", "sd AR")}
    ours = (f"W {lo['W(750 s)']} → {hi['W(750 s)']}: mean AR {100 * ch['mean AR']:+.0f} %, "
            f"sd {100 * ch['sd AR']:+.0f} % (paper's kernels)")
    both = ch["mean AR"] < 0 and ch["sd AR"] < 0
    verdict = "agrees" if both and ch["sd AR"] < ch["mean AR"] else ("partly" if both else "disagrees")
    return row(ours, verdict, ctx.results / FIG21B,
               "" if verdict == "agrees" else "both fall, at about the same relative pace (b stays near 0.5)")


# ---------------------------------------------------------------- kernels (one row per source)

HISTORY = "HISTORY.md"
HISTORY_COLS = ("breaks", "A", "p", "c", "daughters mean, sd")


class Kernels:
    """One source of fitted kernels: a paper-kernels-NAME.json, or HISTORY.md's default-scene runs."""

    def __init__(self, name, path, results):
        self.name, self.path, self.results = name, path, results

    def data(self):
        if self.path.name == HISTORY:
            return history_kernels(self.results)
        d = read_json(self.path)
        if self.name == "default" and "daughters" not in d:  # kernel_study.py does not write them
            try:
                d["daughters"] = history_kernels(self.results)["daughters"]
            except Exception:  # noqa: BLE001 -- then the daughter rows say "not yet reproduced"
                pass
        return d

    def label(self, extra=""):
        where = f"{self.name}, {HISTORY}" if self.path.name == HISTORY else self.name
        return where + (f", {extra}" if extra else "")


def history_kernels(results):
    """The default scene's runs in HISTORY.md (latest last) in the layout of a paper-kernels file."""
    path = results / HISTORY
    runs = md_table(path, "date", needs=HISTORY_COLS)
    last = runs[-1]
    ml = {"events": int(num(last["breaks"])), "date": last["date"]}
    for k in ("A", "p", "c"):
        ml[k], ml[k + "_se"] = mean_sd(last[k])
        ml[k + "_runs"] = [mean_sd(r[k])[0] for r in runs]
    out = {"likelihood": ml}
    parts = re.findall(NUMBER, last["daughters mean, sd"])
    if len(parts) == 2:
        out["daughters"] = {"mean": float(parts[0]), "sd": float(parts[1]), "from": str(path)}
    return out


def role(path):
    """A kernel_study file's role ("study" or "variant"); an unreadable file counts as a study, so its
    rows say why they are not reproduced."""
    try:
        return read_json(path).get("role", "study")
    except Exception:  # noqa: BLE001
        return "study"


def kernel_sources(results):
    files = sorted(f for f in results.glob("paper-kernels-*.json") if role(f) != "variant")
    out = [Kernels(f.stem[len("paper-kernels-"):], f, results) for f in files]
    if not any(k.name == "default" for k in out) and (results / HISTORY).is_file():
        out.insert(0, Kernels("default", results / HISTORY, results))
    return out


def seed_summary(src, name):
    """(mean, sd, n) of one quantity over a kernel_study file's seeds, or None with fewer than 3."""
    for row_ in src.data().get("summary") or []:
        values = [v for v in row_[3] if v is not None]  # None: that run's fit failed
        if row_[0] == name and len(values) >= 3:
            return row_[1], row_[2], len(values)
    return None


def likelihood(src):
    ml = src.data()["likelihood"]
    for k in ("A", "p", "c"):
        if ml.get(k) is None:
            raise Missing(f"likelihood/{k} is null")
    return ml


def runs_span(ml, key):
    runs = ml.get(key + "_runs")
    return f"; {len(runs)} dated runs span {g(min(runs))} to {g(max(runs))}" if runs and len(runs) > 1 else ""


def likelihood_param(key, paper, why):
    def ours(ctx, src):
        ml = likelihood(src)
        v, se = ml[key], ml.get(key + "_se")
        runs = ml.get(key + "_runs") or []
        if len(runs) > 2 and src.path.name != HISTORY:  # seeds of one scene: the spread between them
            v, se = stats(runs)
            text = pm(v, se, f"mean ± sd over {len(runs)} seeds; " + src.label())
        else:
            text = pm(v, se, "SE; " + src.label(f"{ml.get('events', '?')} events") + runs_span(ml, key))
        verdict = compare(v, paper, se)
        return row(text, verdict, src.path, "" if verdict == "agrees" else why)
    return ours


def summary_row(path, name):
    """One row (name, mean, sd, per-run values) of a kernel_study.py file's summary, or None."""
    rows = read_json(path).get("summary") or [] if path.is_file() else []
    return next((r for r in rows if r[0] == name), None)


def summary_mean(path, name):
    """The mean over seeds of one kernel_study.py summary row, or None."""
    r = summary_row(path, name)
    return r[1] if r else None


def c_why(ctx):
    """Why c differs: each bed's daughters' rate against its originals' and its c, from the kernel studies."""
    beds = {}
    for name in ("default", "half-gaussian", "full-mono", "full-gaussian"):
        path = ctx.results / f"paper-kernels-{name}.json"
        beds[name] = (summary_mean(path, "daughters' rate / originals' rate"), summary_mean(path, "likelihood c"))
    if any(v is None for pair in beds.values() for v in pair):
        return ("one exp(c AR) fitted over classes that hold originals and daughters measures how soon daughters "
                "break again (paper-kernels-causes.md, item 2)")
    ratio = lambda x: f"{x:.2f}" if x < 1 else f"{x:.1f}"  # noqa: E731
    pair = lambda a, b: f"{ratio(beds[a][0])} and {ratio(beds[b][0])}, c {beds[a][1]:.2f} and {beds[b][1]:.2f}"  # noqa: E731
    return (f"c falls as that ratio rises (half-size cell, mono and Gaussian: {pair('default', 'half-gaussian')}; "
            f"full size: {pair('full-mono', 'full-gaussian')}): one exp(c AR) fitted over classes that hold originals "
            "and daughters measures how soon daughters break again, far sooner in the half-size cell "
            "(paper-kernels-causes.md, item 2)")


def c_param(ctx, src):
    """Fig. 18b's c, explained by how often this bed's daughters break against its originals (AR 6-10)."""
    data = src.data() if src.path.name != HISTORY else {}
    # The mean over seeds where kernel_study.py summarised them, else the first run's groups.
    ratio = next((r[1] for r in data.get("summary") or [] if r[0] == "daughters' rate / originals' rate"), None)
    if ratio is None:
        groups = (data.get("anatomy") or {}).get("groups") or {}
        try:
            ratio = groups["daughters"]["rate"] / groups["originals"]["rate"]
        except (KeyError, TypeError, ZeroDivisionError):
            ratio = None
    here = f"daughters (AR 6–10) break at {ratio:.2g}× the originals' rate here; " if ratio is not None else ""
    return likelihood_param("c", 0.5, here + c_why(ctx))(ctx, src)


def rate_rises_with_ar(ctx, src):
    ml = likelihood(src)
    c, se = ml["c"], ml.get("c_se") or 0.0
    verdict = "agrees" if c - K * se > 0 else "disagrees"
    return row(f"c = {pm(c, se, 'SE; ' + src.label())}", verdict, src.path,
               "" if verdict == "agrees" else "our rate does not grow with AR on this scene (c not above 0)")


def paper_method_p(ctx, src):
    d = src.data()
    if "paper_method" not in d:
        raise Missing(f"no paper_method in {src.path.name}")
    pmth = d["paper_method"]
    cum = pmth.get("cumulative") or {}
    if cum.get("p") is None:
        raise Missing("paper_method/cumulative/p missing")
    parts, verdict_on = [], (cum["p"], cum.get("p_se"))
    for r in ("interval", "cumulative"):
        power, lns = seed_summary(src, f"paper method ({r}) p, power fit"), seed_summary(src, f"paper method ({r}) p, ln-S fit")
        if power and lns:
            parts.append(f"{r}: power fit {pm(power[0], power[1])}, ln-S fit {pm(lns[0], lns[1])}")
            if r == "cumulative":
                verdict_on = power[:2]
        elif isinstance(pmth.get(r), dict):
            col = pmth[r].get("collapse") or {}
            parts.append(f"{r}: power fit {pm(pmth[r]['p'], pmth[r].get('p_se'))}"
                         + (f", ln-S fit {pm(col['p'], col.get('p_se'))}" if col.get("p") is not None else ""))
    seeds = seed_summary(src, "paper method (cumulative) p, power fit")
    what = f"mean ± sd over {seeds[2]} seeds; " if seeds else "SE; "
    verdict = compare(verdict_on[0], 0.5, verdict_on[1])
    lns = seed_summary(src, "paper method (cumulative) p, ln-S fit")
    lns_agrees = bool(lns) and compare(lns[0], 0.5, lns[1]) == "agrees"
    why = ("read per interval the paper's method gives p < 0 like ours; read as cumulative breaks (a rate W^p becomes "
           "W^(p+1)) it gives the paper's +0.5" if verdict == "agrees" else
           "the cumulative reading's power fit misses 0.5 here; its ln-S fit (a line through ln S against ln W) "
           "gives 0.5 within the seeds' spread" if lns_agrees else
           "even Eq. 12's cumulative reading does not give 0.5 here")
    return row("; ".join(parts) + f" ({what}{src.label()})", verdict, src.path, why)


def rate_falls(ctx, src):
    d = src.data()
    a = d.get("anatomy")
    if a:
        slope = a["groups"]["all"]["slope_in_W"]
        share = (a.get("burst") or {}).get("fraction_of_events_in_first_1pc_of_W")
        ours = f"rate per particle ∝ W^{g(slope, 2)} (AR 6–10)"
        ours += f"; {100 * share:.0f} % of breaks in the first 1 % of W" if share is not None else ""
        falls = slope is not None and slope < 0
    else:
        ml = likelihood(src)
        ours = f"rate per particle ∝ W^p, p = {pm(ml['p'], ml.get('p_se'))}"
        falls = ml["p"] + K * (ml.get("p_se") or 0.0) < 0
    return row(ours + f" ({src.label()})", "agrees" if falls else "disagrees", src.path,
               "" if falls else "our rate per particle does not fall with W")


def daughters(key, paper):
    def why(v):
        if key == "sd":
            return (f"{'wider' if v > paper else 'narrower'} daughter law than the paper's on this scene"
                    + ("; the Gaussian 12/2 beds give 0.11-0.13" if v > 0.14 else ""))
        return "the daughters' mean is off the midpoint"

    def ours(ctx, src):
        d = src.data().get("daughters")
        if not isinstance(d, dict) or d.get(key) is None:
            raise Missing(f"{src.path.name} has no daughters/{key}")
        v, se = d[key], d.get(key + "_se", (d.get("standard_errors") or {}).get(key))
        what = ("SE; " if se is not None else "") + src.label()
        seeds = seed_summary(src, f"daughter {key}")
        if seeds:
            v, se = seeds[:2]
            what = f"mean ± sd over {seeds[2]} seeds; " + src.label()
        verdict = compare(v, paper, se)
        link = pathlib.Path(d["from"]) if d.get("from") else src.path
        return row(pm(v, se, what), verdict, link, "" if verdict == "agrees" else why(v))
    return ours


def fines_curve(ctx, src):
    """Fig. 10's shape: the share of the run's final fines reached in the first quarter of its W."""
    fn = (src.data().get("runs") or [{}])[0].get("fines")
    if not fn or len(fn.get("work", [])) < 4 or not fn["mass_fraction"][-1] > 0:
        raise Missing(f"no fines series in {src.path.name}")
    W, m = fn["work"], fn["mass_fraction"]
    quarter = next(v for w, v in zip(W, m) if w >= 0.25 * W[-1])
    share = quarter / m[-1]
    verdict = "agrees" if share > 0.25 else "disagrees"  # a straight line would reach 25 %
    return row(f"{100 * m[-1]:.2f} % at W = {g(W[-1], 2)}; {100 * share:.0f} % of it in the first quarter of W ({src.label()})",
               verdict, src.path, "" if verdict == "agrees" else "our fines grow no faster early than late")


def daughters_per_parent(ctx, src):
    """Fig. 20's self-similarity: the parent classes' sd of the fraction against one common sd (χ²).
    Seeds are independent, so their χ² and degrees of freedom add."""
    per_run = [r.get("daughters_by_parent") or {} for r in src.data().get("runs") or []]
    per_run = [dp for dp in per_run if "chi2" in dp]
    if not per_run:
        raise Missing(f"no daughters_by_parent in {src.path.name}")
    chi2, dof = sum(dp["chi2"] for dp in per_run), sum(dp["dof"] for dp in per_run)
    sds = ", ".join(f"AR {c['parent_ar']}: {c['sd']:.3f}" for c in per_run[0]["classes"])
    ok = chi2 <= dof + 2 * math.sqrt(2 * dof)  # within 2 sd of a chi-square's mean
    if len(per_run) == 1:
        ours = f"sd by parent class {sds}; χ² {chi2:.1f} on {dof} dof ({src.label()}, one seed)"
    else:
        each = ", ".join(f"{dp['chi2']:.1f}/{dp['dof']}" for dp in per_run)
        ours = (f"sd by parent class {sds} (first seed); χ²/dof per seed {each}, "
                f"summed {chi2:.1f} on {dof} dof ({src.label()}, {len(per_run)} seeds)")
    return row(ours, "agrees" if ok else "disagrees", src.path,
               "" if ok else "the daughter law's width changes with the parent class")


def stress_falls(ctx):
    """Fig. 18b's dotted curve from any kernel_study file whose run recorded the particles' stress."""
    for f in sorted(ctx.results.glob("paper-kernels-*.json")):
        try:
            ps = (read_json(f).get("runs") or [{}])[0].get("particle_stress")
        except Exception:  # noqa: BLE001
            continue
        if not ps or len(ps.get("mean_ratio", [])) < 20:
            continue
        m = ps["mean_ratio"]
        q = len(m) // 10
        first, last = sum(m[:q]) / q, sum(m[-q:]) / q
        k = ps.get("rate_exponent_in_mean_stress")
        text = (f"mean σ_p/σ_Y {first:.3f} (first tenth of W) → {last:.3f} (last tenth)"
                + (f"; the break rate ∝ (mean stress)^{k:.1f}" if k is not None else "") + f" ({f.stem[len('paper-kernels-'):]})")
        verdict = "agrees" if last < first else "disagrees"
        return row(text, verdict, f, "" if verdict == "agrees" else "our bed's stress does not fall")
    raise Missing("no paper-kernels file with particle_stress")


def family_why(name, families):
    """Why a family claim does not agree, with the numbers read from paper-families.json."""
    if name == "initial_ar":
        run = families["runs"]["ar6"]
        events = run.get("events_seeds", [run["events"]])
        return (f"3 revolutions on the half-size cell are too little work: the AR 6 bed has hardly broken "
                f"({sum(events) / len(events):.0f} breaks, mean of {len(events)} seed(s)); the paper's beds had 10 at full size")
    if name == "daughters":
        layers = families["daughter_layers"]
        runs = [r for rs in layers["runs"].values() for r in rs]
        sweep = [r["sd_in_sweep"] for r in runs]
        edge = runs[0]["blade_lower_edge"]
        share = [sum(r["share_in_sweep"] for r in rs) / len(rs) for rs in layers["runs"].values()]  # per variant
        return (f"a mix of two populations: breaks above the blades have the same width in every variant (next row), "
                f"those in the blades' sweep are wider (sd {min(sweep):.2f}-{max(sweep):.2f}; on the half-size cell the "
                f"blades' lower edge is at {edge * 1e3:.0f} mm, mid-height of a rod lying on the floor), and their share "
                f"falls from {100 * max(share):.0f} % to {100 * min(share):.0f} % as the load grows")
    return "half-size cell, 3 revolutions"


def family(name):
    """A family of bench/paper/families.py (paper-families.json): one seed per variant on the
    half-size cell, judged against twice the base case's seed sd."""
    def ours(ctx):
        path = ctx.results / "paper-families.json"
        c = next((c for c in read_json(path)["claims"] if c["family"] == name), None)
        if not c or "ours" not in c:
            raise Missing(f"no family {name} in {path.name}")
        seeds = len(next(iter(read_json(path)["runs"].values())).get("events_seeds", [1]))
        why = "" if c["verdict"] == "agrees" else family_why(name, read_json(path))
        return row(c["ours"] + f" (half-size cell, mean of {seeds} seed(s) per variant)", c["verdict"], path, why)
    return ours


def daughters_above_blades(ctx):
    """Fig. 20's family claim for the breaks above the blades alone (families.py's split)."""
    path = ctx.results / "paper-families.json"
    layers = read_json(path).get("daughter_layers")
    if not layers:
        raise Missing(f"no daughter_layers in {path.name}")
    fam = layers["families"]["sd_above"]
    sds = [r["sd_above"] for runs in layers["runs"].values() for r in runs]
    text = (f"sd of the cut fraction above the blades {min(sds):.3f}-{max(sds):.3f} over {len(sds)} runs; families' "
            f"spreads {', '.join(f'{v:.3f}' for v in fam['spreads'].values())} against twice the seed sd "
            f"{fam['tolerance']:.3f} (half-size cell)")
    return row(text, fam["verdict"], path, "" if fam["verdict"] == "agrees" else "see paper-families.md")


def fig11(key):
    """Fig. 11a's claims from bench/paper/fig11_stress.py (paper-fig11.json)."""
    def ours(ctx):
        path = ctx.results / "paper-fig11.json"
        d = read_json(path)
        v = d["claims"].get(key)
        if v is None:
            raise Missing(f"{path.name} cannot judge {key} (too few runs)")
        if key == "same_per_ar":
            worst = max(x["pair_tv_max"] for x in d["per_ar"].values())
            seed = max(d["seed_tv_max"].values())
            text = f"largest total variation between (L, D) pairs of one AR {worst:.3f}, between seeds {seed:.3f}"
        else:
            text = "mean σ_p/σ_Y " + ", ".join(f"AR {a}: {m:.4f}" for a, m in d["mean_ratio_by_ar"].items())
        return row(text + " (half-size cell)", v, path, "" if v == "agrees" else "see paper-fig11.md")
    return ours


def seeds_per_start(claim):
    n = claim.get("seeds", 1)
    return f"mean of {n} seeds per start" if n > 1 else "one seed each"


def summed_over(test):
    n = test.get("tests", 1)
    return f"; the tests of {n} seeds summed" if n > 1 else ""


def fig14_why(fam, c):
    """Why the starts have not met, with the numbers of the claim."""
    m, s = c["final_mean_ar"], c["final_sd_ar"]
    if fam == "sd" and "initial_sd_ar" in c:
        s0 = c["initial_sd_ar"]
        return (f"3 revolutions on the half-size cell: the sd of AR has closed in (spread {max(s0) - min(s0):.2f} → "
                f"{max(s) - min(s):.2f}), but the narrowest start, with the fewest long needles (which break most: c > 0), "
                f"keeps the highest mean ({m[0] - m[-1]:+.2f} against the widest)")
    m0 = c["initial_mean_ar"]
    return (f"3 revolutions on the half-size cell: the starts have not met yet (spread of the means "
            f"{max(m0) - min(m0):.2f} → {max(m) - min(m):.2f})")


def fig14(fam):
    """Fig. 14's collapse claims from bench/paper/fig14_19.py (paper-fig14-19.json)."""
    def ours(ctx):
        path = ctx.results / "paper-fig14-19.json"
        c = read_json(path)["claims"].get(fam)
        if not c or c.get("verdict") is None:
            raise Missing(f"no family {fam} in {path.name}")
        text = (f"final mean AR {', '.join(f'{x:.2f}' for x in c['final_mean_ar'])} from "
                f"{', '.join(f'{x:.2f}' for x in c['initial_mean_ar'])}; sd {', '.join(f'{x:.2f}' for x in c['final_sd_ar'])}; "
                f"twice the seed sd of a difference {c['tolerance_mean']:.2f}, {c['tolerance_sd']:.2f}"
                + (f"; a log-normal (Eq. 13) misses each final distribution by total variation "
                   f"{', '.join(f'{x:.2f}' for x in c['lognormal_tv'])}" if "lognormal_tv" in c else "")
                + f" (half-size cell, 3 revolutions, {seeds_per_start(c)})")
        return row(text, c["verdict"], path, "" if c["verdict"] == "agrees" else fig14_why(fam, c))
    return ours


def fig19(fam):
    """Fig. 19's collapse claims: the likelihood-ratio test of one curve (bench/paper/fig14_19.py)."""
    def ours(ctx):
        path = ctx.results / "paper-fig14-19.json"
        c = read_json(path)["claims"].get(f"fig19_{fam}")
        if not c or c.get("verdict") is None:
            raise Missing(f"no collapse test for {fam} in {path.name} (fig14_19.py --seed-kernels)")
        t, seeds = c["test"], c["seeds"]
        by_parent = ", ".join(f"AR {k}: p {t[k]['p']:.2g}" for k in ("6", "8", "10"))
        text = (f"one curve for all starts: LR {t['all']['lr']:.1f} on {t['all']['df']} df, p {t['all']['p']:.2g} ({by_parent}); "
                f"between seeds of a start p {seeds['p']:.2g} (half-size cell, 3 revolutions{summed_over(t['all'])})")
        a = t["all"]
        if "p_with_work" not in a:
            work = "at equal mean AR the start with more work behind it breaks less (our rate falls with W, Fig. 18b's p)"
        elif min(v.get("p_with_work", 1.0) for v in c.get("seeds_by_parent", {"all": seeds}).values()) < 0.05:
            worst = min(c.get("seeds_by_parent", {"all": seeds}).items(), key=lambda kv: kv[1]["p_with_work"])
            work = ("at equal mean AR the starts' rates differ; our rate falls with W (Fig. 18b's p), so a start with "
                    "more work behind it may break less, but whether the work accounts for the difference these runs "
                    "cannot tell: with a term in ln W the test is not calibrated (between seeds of a start it gives p "
                    f"{worst[1]['p_with_work']:.2g} for parents {'AR 6, 8, 10' if worst[0] == 'all' else 'AR ' + worst[0]}; "
                    "within a run the mean AR and ln W move together)")
        elif a["p_with_work"] >= 0.05:
            work = (f"at equal mean AR the start with more work behind it breaks less: with a term in ln W the starts "
                    f"share one curve (LR {a['lr_with_work']:.1f} on {a['df_with_work']} df, p {a['p_with_work']:.2g}; our "
                    f"rate falls with W, Fig. 18b's p)")
        else:
            work = (f"not the work alone: with a term in ln W the starts still differ (LR {a['lr_with_work']:.1f} on "
                    f"{a['df_with_work']} df, p {a['p_with_work']:.2g})")
        why = {"mean": work,
               "sd": work + "; and at AR 6 the narrow starts hold almost no originals (a Gaussian of mean 10 puts 0.02 %, "
                     "1 % and 4 % below AR 6.5 for sd 1, 1.5, 2): their AR 6 parents are fresh daughters, whose rate "
                     "depends on age, as in the mono bed"}[fam]
        return row(text, c["verdict"], path, "" if c["verdict"] == "agrees" else why)
    return ours


def fig9_runs(doc):
    """The runs of a Fig. 9 results file: its seeds (bench/paper/fig9_seeds.py), or the file itself."""
    return doc.get("seeds") or [doc]


def seeds_note(runs):
    return f"{len(runs)} seeds" if len(runs) > 1 else "one run"


def fig9(what, name="paper-fig9.json", label="default scene, half-size cell"):
    """Fig. 9's claims from bench/results/NAME (bench/paper/fig9_maps.py, lower slab), in every seed."""
    def ours(ctx):
        path = ctx.results / name
        runs = fig9_runs(read_json(path))
        lower = [[m for m in r["maps"] if m["height_D"] == 4.0] for r in runs]
        mean = lambda key, k, maps: sum(m[k][key] for m in maps) / len(maps)  # noqa: E731  over the seeds, map k
        if what == "ar":
            ar = [[m for m in maps if m["quantity"] == "mean_aspect_ratio"] for maps in lower]
            front = ", ".join(f"{mean('mean_ar_front', k, ar):.1f} / {mean('mean_ar_not_front', k, ar):.1f}"
                              for k in range(len(ar[0])))
            ok = all(m["mean_ar_front"] < m["mean_ar_not_front"] for maps in ar for m in maps)
            revs = ", ".join(f"{m['revolution']:g}" for m in ar[0])
            text = f"4 D above the base, mean AR in front of a blade / elsewhere, revolutions {revs}: {front}"
        else:
            ev = [[m for m in maps if m["quantity"] != "mean_aspect_ratio"] for maps in lower]
            front = ", ".join(f"{100 * mean('front_fraction', k, ev):.0f} %" for k in range(len(ev[0])))
            wall = ", ".join(f"{100 * mean('wall_fraction', k, ev):.0f} %" for k in range(len(ev[0])))
            # Maps of a dozen breaks or fewer say nothing either way (a binomial z below 2 there).
            told = [m for maps in ev for m in maps if m["events"] > 12]
            ok = all(m["front_fraction"] > 2 * m["front_fraction_uniform"] and m["wall_fraction"] > m["wall_fraction_uniform"]
                     for m in told)
            text = f"4 D above the base, breaks within 30° in front of a blade {front} (17 % if uniform), near the wall {wall} (33 %)"
        where = f"{label}; mean of {len(runs)} seeds, the verdict in every seed" if len(runs) > 1 else label
        return row(text + f" ({where})", "agrees" if ok else "disagrees", path.with_suffix(".md"),
                   "" if ok else "not where the paper sees it" + (" in every seed" if len(runs) > 1 else ""))
    return ours


def fig9_slabs(ctx):
    """Breaks in the slab at 20 D against the one at 4 D, per revolution (full-size run), each seed."""
    path = ctx.results / "paper-fig9-full.json"
    runs = fig9_runs(read_json(path))
    first, later, zs = [], [], []
    for r in runs:
        per = r["breaks_per_revolution"]
        up, low = per["slabs"][per["heights_D"].index(20.0)], per["slabs"][per["heights_D"].index(4.0)]
        first.append((up[0], low[0]))
        u, lo = sum(up[1:]), sum(low[1:])
        later.append((u, lo))
        zs.append((u - lo) / math.sqrt(max(1, u + lo)))
    n = len(runs[0]["breaks_per_revolution"]["all"])
    upper_later = all(z > 2 for z in zs)  # each seed's excess beyond its Poisson noise
    verdict = "agrees" if upper_later and all(u > lo for u, lo in first) else "partly" if upper_later else "disagrees"
    text = ("breaks in the slabs at 20 D / 4 D: revolution 1 " + ", ".join(f"{u} / {lo}" for u, lo in first)
            + f"; revolutions 2-{n} " + ", ".join(f"{u} / {lo}" for u, lo in later)
            + f" (Poisson z {', '.join(f'{z:.1f}' for z in zs)}; full-size section 5.5 case, {seeds_note(runs)})")
    return row(text, verdict, path.with_suffix(".md"),
               "" if verdict == "agrees" else "the first revolution's burst, when breakage is switched on in a loaded bed, "
               "falls at the base where the blades press it; after it the upper slab breaks more, as in the paper")


def first_revolution(ctx):
    path = ctx.results / "paper-fig9-full.json"
    runs = fig9_runs(read_json(path))
    per = [r["breaks_per_revolution"]["all"] for r in runs]
    ok = all(p[0] == max(p) for p in per)
    shares = ", ".join(f"{100 * p[0] / sum(p):.0f} %" for p in per)
    then = "; ".join(", ".join(f"{x:,}" for x in p[1:]) for p in per)
    return row(f"{shares} of the breaks of {len(per[0])} revolutions in the first; then {then} "
               f"(full-size section 5.5 case, {seeds_note(runs)})", "agrees" if ok else "disagrees",
               path.with_suffix(".md"), "")


def fig12_cell(d):
    """One cell's final mean and sd of AR per size, against twice the seed sd of a difference."""
    m = ", ".join(f"{v:.2f}" for v in d["final_mean_ar"].values())
    sd = ", ".join(f"{v:.2f}" for v in d["final_sd_ar"].values())
    seeds = d.get("seeds", 1)
    per = f"mean of {seeds} seeds per size" if seeds > 1 else "one seed per size"
    sizes = ", ".join({"d20": "2", "d25": "2.5", "d30": "3"}[n] for n in d["final_mean_ar"])
    return f"final mean AR {m}, sd {sd} for D {sizes} mm; twice the seed sd of a difference {d['tolerance_mean']:.2f}, " \
           f"{d['tolerance_sd']:.2f} ({per})"


def fig12(ctx):
    """Fig. 12 in the paper's (full-size) cell where that family ran, beside the half-size cell."""
    path = ctx.results / "paper-fig11b-12.json"
    d = read_json(path)
    bpp = lambda x: ", ".join(f"{v:.2f}" for v in x.get("breaks_per_original", {}).values())  # noqa: E731
    full = d.get("full")
    if not full:
        return row(fig12_cell(d) + " (half-size cell)", d["verdict_fig12"], path,
                   "" if d["verdict_fig12"] == "agrees" else
                   f"the larger needles break less per original ({bpp(d)} for D 2, 2.5, 3 mm) under the same stresses; "
                   "left: the cell against the needle (the full-size family would tell)")
    gap = d["cells"]["size_gap"]
    floor = lambda s: f"{100 * s['floor'] / s['all']:.0f} %"  # noqa: E731
    text = f"full-size cell: {fig12_cell(full)}; half-size cell: {fig12_cell(d)}"
    if full["verdict_fig12"] == "agrees":
        why = ""
    else:
        why = (f"the size does not drop out in either cell, and the small cell does not stand in for the full one: D 3 mm "
               f"ends {signed((gap['full'], gap['full_sd']), 2)} in mean AR against D 2 mm in the full-size cell, "
               f"{signed((gap['half'], gap['half_sd']), 2)} in the half-size one (breaks per original {bpp(full)} full, {bpp(d)} "
               "half); most of that difference in breaks lies within 5 mm of the floor "
               f"({floor(d['cells']['floor_share_full-size'])} full-size, {floor(d['cells']['floor_share_half-size'])} "
               "half-size), under the blades, whose gap to the floor is fixed in mm, so that its ratio to D varies along "
               "Table 5's family: a length the paper's dimensional analysis does not list" + gap_test(d))
    return row(text, full["verdict_fig12"], path.with_suffix(".md"), why)


def breaks_gap(g):
    """One cell's floor-gap test: D 3 mm less D 2 mm in breaks per original, the gap fixed and scaled."""
    (f, _), (s, sd) = g["fixed"]["breaks"], g["scaled"]["breaks"]
    return (f"breaks per original, D 3 mm less D 2 mm, {f:+.3f} with the gap fixed in mm, {s:+.3f}"
            + (f" ± {sd:.3f}" if sd is not None else "") + " with it scaled with D")


def gap_test(d):
    """What the families with the blades' floor gap scaled with D say (fig11b_12.py --gap)."""
    parts = [f"{cell}: {breaks_gap(g)} ({100 * g['removed']:.0f} % removed; {g['family']['seeds']} seeds): the floor gap is "
             f"{g['verdict']}" for cell, g in (d.get("gap") or {}).items()]
    return "; scaling that gap with D, " + "; ".join(parts) if parts else ""


def fig12_gap(ctx):
    """Fig. 12 in the full-size cell with the blades' gap to the floor scaled with D
    (fig11b_12.py --full-gap): whether the sizes coincide once that length scales too."""
    path = ctx.results / "paper-fig11b-12.json"
    g = read_json(path)["gap"]["full-size cell"]
    fam = g["family"]
    verdict = fam["verdict_fig12"]
    why = "" if verdict == "agrees" else (
        f"the means coincide (spread {max(fam['final_mean_ar'].values()) - min(fam['final_mean_ar'].values()):.2f}) but the "
        f"sd of AR spreads {max(fam['final_sd_ar'].values()) - min(fam['final_sd_ar'].values()):.2f} against "
        f"{fam['tolerance_sd']:.2f}" + still_fixed(fam) + scaled_cell_test(ctx))
    return row(fig12_cell(fam) + "; " + breaks_gap(g), verdict, path.with_suffix(".md"), why)


SCALED_CELL = "paper-fig12-scaled-cell.json"


def scaled_cell_test(ctx):
    """What D 3 mm in the full-size cell scaled 1.5x under complete similarity says of the lengths
    still fixed in mm (fig12_scaled_cell.py --similar-cell), or that it has not run."""
    path = ctx.results / SCALED_CELL
    c = read_json(path)["sd_step"].get("d30_similar") if path.is_file() else None
    if c is None:
        return "; not yet tested"
    return (f"; D 3 mm in the cell scaled 1.5× with every group of Table 3 kept gives a step of {signed(c['scaled']['sd_ar'])}: "
            f"those lengths are {c['verdict']} (rows below)")


def fig12_similar_cell(ctx):
    """Fig. 12 under complete similarity: D 2 mm in the full-size cell against D 3 mm in that cell
    scaled 1.5x with g and the impeller's speed scaled, every group of Table 3 kept."""
    path = ctx.results / SCALED_CELL
    sc = read_json(path)
    f, c = sc["fig12"]["d30_similar"], sc["sd_step"]["d30_similar"]
    text = (f"final mean AR {f['final_mean_ar'][0]:.2f}, {f['final_mean_ar'][1]:.2f}, sd {f['final_sd_ar'][0]:.3f}, "
            f"{f['final_sd_ar'][1]:.3f} for D 2 mm and D 3 mm; twice the seed sd of a difference {f['tolerance_mean']:.2f}, "
            f"{f['tolerance_sd']:.3f} (mean of {len(sc['settings']['d20']['sd_ar'])} seeds); sd of AR, D 3 mm less D 2 mm: "
            f"{signed(c['scaled']['sd_ar'])}, against {signed(c['gap_scaled']['sd_ar'])} with only the floor gap scaled")
    if f["verdict"] == "agrees" and c["verdict"] == "the cause":
        why = ("the sd step of the row above goes once the cell and the blades scale with the needle too: it came from the "
               "lengths fixed in mm along Table 5's family")
    elif f["verdict"] == "agrees":
        why = f"the lengths fixed in mm as the cause of the sd step above: {c['verdict']}"
    else:
        why = "a complete similarity should reproduce D 2 mm: a length or time in mm or s that the scene does not scale"
    return row(text, f["verdict"], path.with_suffix(".md"), why)


def table3_group(name, paper_reason):
    """One group of Table 3 the paper sets aside, changed alone between two whole-cell scalings of
    D 3 mm (fig12_scaled_cell.py): its values, what the change does, and the verdict against
    twice the seeds' sd."""
    def claim(ctx):
        path = ctx.results / SCALED_CELL
        sc = read_json(path)
        e, gs = sc["groups"][name], sc["group_values"]
        g0, g1 = gs[e["from"]], gs[e["to"]]
        text = (f"Table 4 cell: Fr {gs['d20']['froude']:.2f}, σ_lid D_c²/(M_p g) {gs['d20']['lid_over_weight']:.2f}; D 3 mm in "
                f"the cell ×1.5 with {e['what']} changed ({g0[name]:.2f} → {g1[name]:.2f}): final mean AR "
                f"{signed(e['mean_ar'], 2)}, sd {signed(e['sd_ar'])}, breaks per original {signed(e['breaks'])} "
                f"({len(sc['settings']['d20']['sd_ar'])} seeds each)")
        if not e["differs"]:
            return row(text, "agrees", path.with_suffix(".md"))
        return row(text, "disagrees", path.with_suffix(".md"), paper_reason(gs["d20"]))
    return claim


def still_fixed(fam):
    """The sd of AR's step from the smallest size to the largest, and the cell's lengths that stay
    fixed in mm along Table 5's family once the floor gap scales."""
    sizes = list(fam["final_sd_ar_seeds"])
    lo, hi = fam["final_sd_ar_seeds"][sizes[0]], fam["final_sd_ar_seeds"][sizes[-1]]
    (m_lo, s_lo), (m_hi, s_hi) = stats(lo), stats(hi)
    step, se = m_hi - m_lo, math.sqrt(s_lo ** 2 / len(lo) + s_hi ** 2 / len(hi))
    cells = [fam["causes"][s][0] for s in sizes]
    return (f": from the smallest needles to the largest it grows by {step:.3f} ± {se:.3f} ({100 * step / m_lo:.1f} % of it); "
            "still fixed in mm along the family, so not scaled with the needles: the cell (D_c/L "
            + ", ".join(f"{c['cell_diameter_over_L']:.1f}" for c in cells) + "), which the paper's analysis sets aside "
            "as large, and the blades' height (B/L " + ", ".join(f"{c['blade_height_over_L']:.2f}" for c in cells)
            + ")")


def fig11b_cell(d, cell):
    """One cell's Fig. 11b: the mean stress by revolution, and the permutation test of the sizes'
    distributions against the seeds' (Bonferroni over the revolutions tested)."""
    means = d["stress_mean_by_revolution"]
    falls = d.get("stress_falls", all(list(v.values())[-1] < list(v.values())[0] for v in means.values()))
    test = d.get("stress_test") or {}
    text = "mean σ_p/σ_Y after 0-3 revolutions: " + "; ".join(
        f"{n}: {', '.join(f'{x:.3f}' for x in v.values())}" for n, v in means.items())
    if not test:
        return text + f" ({cell})", falls, None
    p = min(v["p"] for v in test.values())
    p_min = max(v.get("p_min", 0.0) for v in test.values())
    if p_min > 0.05 / len(test):  # too few seeds: the test cannot reject
        return text + f" ({cell}, {d.get('seeds', 1)} seeds per size: too few for the permutation test, whose smallest p " \
                      f"is {p_min:.3f})", falls, None
    text += f"; {permutation_text(test)} ({cell}, {d.get('seeds', 1)} seeds per size)"
    return text, falls, p >= 0.05 / len(test)


def fig11b(ctx):
    """Fig. 11b in the paper's (full-size) cell where that family ran, beside the half-size cell."""
    path = ctx.results / "paper-fig11b-12.json"
    d = read_json(path)
    text, falls, same = fig11b_cell(d, "half-size cell")
    if d.get("full"):
        full_text, falls, same = fig11b_cell(d["full"], "full-size cell")
        text = f"full-size cell: {full_text}; half-size cell: {text}"
        path = path.with_suffix(".md")
    if same is None:
        return row(text, "partly" if falls else "disagrees", path,
                   "falls with the revolutions; the sizes' agreement cannot be judged against the seeds yet" if falls
                   else "the stress does not fall with the revolutions")
    verdict = "agrees" if falls and same else "partly" if falls or same else "disagrees"
    why = "" if verdict == "agrees" else ("the stress does not fall with the revolutions in every run" if same else
                                          "the sizes' distributions differ by more than the seeds'")
    scaled = (d.get("gap") or {}).get("full-size cell")
    if scaled and not same:
        why += "; " + fig11b_scaled(scaled["family"])
    return row(text, verdict, path, why)


def fig11b_scaled(fam):
    """Fig. 11b's test in the full-size family with the blades' floor gap scaled with D."""
    test = fam.get("stress_test") or {}
    where = f"with the blades' gap to the floor scaled with D (full-size cell, {fam.get('seeds', 1)} seeds per size)"
    if not test:
        return where + ": no test (one seed)"
    p, p_min = min(v["p"] for v in test.values()), max(v.get("p_min", 0.0) for v in test.values())
    if p_min > 0.05 / len(test):
        return where + f": too few runs for the permutation test (smallest p {p_min:.3f})"
    return f"{where}: {permutation_text(test)}: " + ("they do not differ" if p >= 0.05 / len(test) else "they still differ")


def permutation_text(test):
    """Fig. 11b's permutation test in words: the total variations by revolution and the smallest p."""
    return ("total variation between runs of different sizes " + ", ".join(f"{v['between_sizes']:.3f}" for v in test.values())
            + ", of one size " + ", ".join(f"{v['between_seeds']:.3f}" for v in test.values())
            + f", smallest permutation p {min(v['p'] for v in test.values()):.2g}")


def table5(ctx):
    """Table 5's (AR, D) pairs against those of data/workflows/sweep-stress.yaml."""
    path = ROOT / "data" / "workflows" / "sweep-stress.yaml"
    pairs = {(float(a), round(2000 * float(r), 2)) for a, r in re.findall(
        r"/particles/0/aspect_ratio: ([0-9.]+), /particles/0/radius: ([0-9.]+)", path.read_text(encoding="utf-8"))}
    want = {(float(a), d) for a in (4, 6, 8, 10) for d in (2.0, 2.5, 3.0)}
    ok = want <= pairs
    return row(f"{len(want & pairs)} of 12 (AR, D) pairs in the stress sweep, L = AR D", "agrees" if ok else "disagrees", path,
               "" if ok else "pairs missing: " + ", ".join(f"AR {a:g} D {d:g}" for a, d in sorted(want - pairs)))


TV_MATCH = 0.05  # "match well": the two distributions share at least 95 % of their mass at every time


def in_sample(ctx, src):
    ins = src.data().get("in_sample")
    if not ins:
        raise Missing(f"no in_sample distances in {src.path.name} (kernel_study.py --report)")
    runs = ins.get("per_run") or [ins]  # files written before kernel_study kept one report's fields at the top
    first = runs[0]
    if len(runs) == 1:
        ok = first["max_total_variation"] <= TV_MATCH
        ours = (f"at {first['rows']} times: total variation ≤ {first['max_total_variation']:.3f}, "
                f"W1 ≤ {first['max_wasserstein1']:.3f}, mean AR within {first['max_mean_ar_difference']:.3f} ({src.label()})")
    else:  # each seed's PBM runs with that seed's own kernels; the verdict reads the seeds' mean
        tv = [r["max_total_variation"] for r in runs]
        ok = sum(tv) / len(tv) <= TV_MATCH
        each = lambda k: ", ".join(f"{r[k]:.3f}" for r in runs)  # noqa: E731
        ours = (f"largest total variation per seed {each('max_total_variation')} (mean {sum(tv) / len(tv):.3f}), "
                f"W1 {each('max_wasserstein1')}, mean AR {each('max_mean_ar_difference')} "
                f"({src.label()}, {len(runs)} seeds, {first['rows']} times each)")
    return row(ours, "agrees" if ok else "disagrees", src.path, "" if ok else f"total variation above {TV_MATCH}")


# ---------------------------------------------------------------- the claims

P_WHY = ("our rate per unit W falls with W in every bed and variant (originals alone too); "
         "the paper's +0.5 is what Eq. 12 read as cumulative breaks gives from such data (row below)")
CLAIMS = [
    dict(where="Fig. 3", claim="bending moment (and shear) at every plane against beam theory",
         paper="match well", ours=fig3, needs="the three-point bending oracle in tests/dem/test_breakage.cpp"),
    dict(where="Table 1", claim="chalk-compression parameters (15 values)", paper="L 80 mm, D 10 mm, E 527.6 MPa, …",
         ours=table1, needs="data/scenes/chalk-compression.json"),
    dict(where="Fig. 5a", claim="unbreakable sticks load the lid far more than breakable ones",
         paper="significantly larger", ours=fig5a_unbreakable, needs="bench/dem/chalk_study.py results"),
    dict(where="Fig. 5a", claim="breakable loads insensitive to the plane spacing", paper="identical",
         ours=fig5a_spacing, needs="bench/dem/chalk_study.py results"),
    dict(where="Fig. 5b", claim="daughter distributions collapse at plane spacing ≤ D", paper="collapse at ≤ D",
         ours=fig5b, needs="bench/dem/chalk_study.py results"),
    dict(where="Fig. 6", claim="lid load at 70 mm", paper="≈ 1025 N", ours=fig6,
         needs="bench/dem/chalk_study.py results"),
    dict(where="Fig. 7", claim="mode of daughter/initial length", paper="0.5", ours=fig7,
         needs="bench/dem/chalk_study.py results"),
    dict(where="§3.2", claim="more than one plane over strength at once", paper="< 1 % of breaks",
         ours=planes_over, needs="bench/paper/planes_over.py results"),
    dict(where="Table 4", claim="base-case parameters (19 values), paper's cell", paper="16,200 needles, D_c 0.20 m, …",
         ours=table4_full, needs="data/scenes/agitation-cell.json"),
    dict(where="Table 4", claim="the same, in the default scene our DEM rows use", paper="as above",
         ours=table4_small, needs="data/scenes/agitation-cell-small.json"),
    dict(where="Table 4, §5.5", claim="kernel case: Table 4 cell, AR Gaussian mean 12, sd 2", paper="12 / 2",
         ours=table4_kernels, needs="data/scenes/agitation-cell-kernels.json"),
    dict(where="Fig. 9b", claim="smaller particles near the blade and the base", paper="maps", ours=fig9("ar"),
         needs="needs blade-frame field maps of AR at 4D and 20D from the snapshots"),
    dict(where="Fig. 9c", claim="most breaks near the blade tips at the wall", paper="maps", ours=fig9("events"),
         needs="needs blade-frame maps of /events positions (full-size cell)"),
    dict(where="Fig. 9b", claim="smaller particles near the blade and the base (full size)", paper="maps",
         ours=fig9("ar", "paper-fig9-full.json", "full-size section 5.5 case"),
         needs="needs bench/results/paper-fig9-full.json (bench/paper/fig9_maps.py on a full-size run)"),
    dict(where="Fig. 9c", claim="most breaks near the blade tips at the wall (full size)", paper="maps",
         ours=fig9("events", "paper-fig9-full.json", "full-size section 5.5 case"),
         needs="needs bench/results/paper-fig9-full.json (bench/paper/fig9_maps.py on a full-size run)"),
    dict(where="Fig. 9c", claim="more breaks at 20D than at 4D above the base", paper="upper > lower", ours=fig9_slabs,
         needs="needs the full-size cell: 20 D lies above the half-size bed (bench/paper/fig9_maps.py on a full-size run)"),
    dict(where="Fig. 9c", claim="most breaks in the first revolution", paper="first revolution most", ours=first_revolution,
         needs="needs bench/results/paper-fig9-full.json (bench/paper/fig9_maps.py on a full-size run)"),
    dict(where="Fig. 9c", claim="breakage falls with time", paper="falls",
         ours=rate_falls, per_kernels=True, needs="needs bench/results/paper-kernels-NAME.json (bench/paper/kernel_study.py)"),
    dict(where="Fig. 10, §3.2", claim="fines (capping mass loss), AR ≥ 10", paper="< 3 % of the initial mass",
         ours=fines, needs="bench/dem/breakage_test_interval.py results"),
    dict(where="Fig. 10", claim="fines rise fast, then level off", paper="curve", ours=fines_curve, per_kernels=True,
         needs="needs the /fines series in bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 11a", claim="unbreakable stress distribution a function of AR only (Table 5 sizes)",
         paper="identical per AR", ours=fig11("same_per_ar"), needs="needs the Table 5 runs with breakage.stress_every (unbreakable: a high tensile_strength and stress_reference)"),
    dict(where="Fig. 11a", claim="stress falls as AR falls (AR 10, 8, 6, 4)", paper="falls", ours=fig11("falls_with_ar"),
         needs="needs the Table 5 runs with breakage.stress_every (unbreakable: a high tensile_strength and stress_reference)"),
    dict(where="Fig. 11b", claim="breakable stress distributions same across sizes, fall with revolutions",
         paper="identical, falling", ours=fig11b, needs="needs bench/paper/fig11b_12.py on the size sweep (data/workflows/sweep-sizes.yaml)"),
    dict(where="Table 5", claim="L/D combinations for AR 4, 6, 8, 10", paper="D 2.0, 2.5, 3.0 mm", ours=table5,
         needs="needs the Table 5 scenes (unbreakable) and the particle-stress observable"),
    dict(where="Fig. 12", claim="mean and sd of AR against W the same for L/D 20/2, 25/2.5, 30/3 mm",
         paper="identical", ours=fig12, needs="needs bench/paper/fig11b_12.py on the size sweep (data/workflows/sweep-sizes.yaml)"),
    dict(where="Fig. 12", claim="the sizes coincide once the blades' gap to the floor scales with D too (full-size cell)",
         paper="identical (Table 2 lists no such gap)", ours=fig12_gap,
         needs="needs bench/paper/fig11b_12.py --full-gap on data/workflows/sweep-sizes-full-gap.yaml"),
    dict(where="Fig. 12", claim="the sizes coincide under complete similarity (D 3 mm: cell ×1.5, g / 1.5, 30 RPM)",
         paper="identical (the dimensional analysis)", ours=fig12_similar_cell,
         needs="needs bench/paper/fig12_scaled_cell.py --similar-cell on data/workflows/sweep-sizes-similar-cell.yaml"),
    dict(where="§4, Table 3", claim="the lid's force against the bed's weight does not matter",
         paper="set aside (σ_lid D_c²/(M_p g) ≫ 1)", needs="needs bench/paper/fig12_scaled_cell.py --similar-cell and --heavy-cell",
         ours=table3_group("lid_over_weight", lambda g: f"in the Table 4 cell the lid's force is {g['lid_over_weight']:.2f} of "
                           "the bed's weight, not ≫ 1: the bed's own weight loads the needles too, so the lid stress alone "
                           "does not set the breakage")),
    dict(where="§4, Table 3", claim="the Froude number does not matter", paper="set aside (small in an agitation cell)",
         needs="needs bench/paper/fig12_scaled_cell.py --heavy-cell and --scaled-cell",
         ours=table3_group("froude", lambda g: f"Fr is {g['froude']:.2f} in the Table 4 cell at 45 RPM, not small: the blades' "
                           "speed against gravity changes the breakage")),
    dict(where="Fig. 13", claim="AR 6, 8, 10 beds reach the same mean and sd of AR", paper="collapse", ours=family("initial_ar"),
         needs="needs the initial-AR family (data/workflows/sweep-paper.yaml) run and committed"),
    dict(where="Fig. 14a", claim="Gaussian starts mean 8, 10, 12 (sd 2) end the same, log-normal", paper="collapse",
         ours=fig14("mean"), needs="needs the initial-mean family at full size, 10 revolutions"),
    dict(where="Fig. 14b", claim="Gaussian starts sd 1, 1.5, 2 (mean 10) end the same, log-normal", paper="collapse",
         ours=fig14("sd"), needs="needs the initial-sd family at full size, 10 revolutions"),
    dict(where="Fig. 15", claim="more breakage at larger E/σ_Y (2, 10, 20)", paper="mean AR lower", ours=family("modulus"),
         needs="needs the E/σ_Y family (sweep-paper.yaml) at full size"),
    dict(where="Fig. 16", claim="more breakage at larger σ_lid/σ_Y (3.29, 4.38, 6.57e-4)", paper="mean AR lower",
         ours=family("lid"), needs="needs the σ_lid/σ_Y family (sweep-paper.yaml) at full size"),
    dict(where="Fig. 17", claim="breakage per revolution independent of ω (30, 45, 60 rpm)", paper="independent",
         ours=family("speed"), needs="needs the speed family (sweep-paper.yaml) at full size"),
    dict(where="Fig. 18a", claim="specific rate rises with parent AR (6–10)", paper="rises (c = 0.5)",
         ours=rate_rises_with_ar, per_kernels=True, needs="needs bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 18b", claim="A in S_i exp(−c AR) = A W^p", paper="0.055",
         ours=likelihood_param("A", 0.055, "A's scale is tied to p and c, which differ"), per_kernels=True,
         needs="needs bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 18b", claim="p, by the likelihood fit", paper="0.5", ours=likelihood_param("p", 0.5, P_WHY),
         per_kernels=True, needs="needs bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 18b", claim="p, by the paper's method (Eq. 12, three readings)", paper="0.5", ours=paper_method_p,
         per_kernels=True, needs="needs bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 18b", claim="c in exp(−c AR)", paper="0.5",
         ours=c_param,
         per_kernels=True, needs="needs bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 18b", claim="mean particle stress σ_p/σ_Y falls with W", paper="dotted curve", ours=stress_falls,
         needs="needs a run with breakage.stress_every through bench/paper/kernel_study.py"),
    dict(where="Fig. 19a", claim="scaled rate vs mean AR independent of the initial mean (8, 10, 12)",
         paper="independent", ours=fig19("mean"), needs="needs fig14_19.py --seed-kernels (the collapse test)"),
    dict(where="Fig. 19b", claim="scaled rate vs mean AR independent of the initial sd (1, 1.5, 2)",
         paper="independent", ours=fig19("sd"), needs="needs fig14_19.py --seed-kernels (the collapse test)"),
    dict(where="Fig. 20", claim="daughter fraction Gaussian, mean", paper="0.5", ours=daughters("mean", 0.5),
         per_kernels=True, needs="needs a daughters fit in bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 20", claim="daughter fraction Gaussian, sd", paper="0.11", ours=daughters("sd", 0.11),
         per_kernels=True, needs="needs a daughters fit in bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 20", claim="daughter fraction sd, over seeds", paper="0.11", ours=fig20_sd_seeds,
         needs="bench/dem/timestep_study.py results"),
    dict(where="Fig. 20", claim="daughter law the same for every parent AR (6-10)", paper="self-similar",
         ours=daughters_per_parent, per_kernels=True, needs="needs daughters_by_parent in bench/results/paper-kernels-NAME.json"),
    dict(where="Fig. 20", claim="daughter law insensitive to materials and operation", paper="insensitive",
         ours=family("daughters"), needs="needs kernels.json in every run of the sweep-paper families"),
    dict(where="Fig. 20", claim="daughter law insensitive to materials and operation, breaks above the blades",
         paper="insensitive", ours=daughters_above_blades, needs="needs families.py's split of the breaks"),
    dict(where="Fig. 21a", claim="in-sample PBM matches the DEM", paper="match well", ours=in_sample, per_kernels=True,
         needs="needs kernel_study.py --report on the run's pipeline"),
    dict(where="Fig. 21b", claim="log-normal a at 750 s", paper="3.60",
         ours=fig21b_param("a (fit)", 3.60, "no reading gives 3.60: its median e^3.6 = 37 exceeds the start's mean AR 12"),
         needs="bench/paper/fig21b_readings.py results"),
    dict(where="Fig. 21b", claim="log-normal b at 750 s", paper="0.30",
         ours=fig21b_param("b (fit)", 0.30, "only with ω counted in rpm (W 9.55× larger), where breakage has stopped"),
         needs="bench/paper/fig21b_readings.py results"),
    dict(where="Fig. 21b, §6", claim="with more work the mean and sd fall, the sd faster", paper="sd faster",
         ours=fig21b_trend, needs="bench/paper/fig21b_readings.py results"),
]


# ---------------------------------------------------------------- the page

class Ctx:
    def __init__(self, results, out):
        self.results, self.out = results, out

    def link(self, path):
        if path is None:
            return ""
        rel = os.path.relpath(pathlib.Path(path).resolve(), self.out.resolve().parent)
        return f"[{pathlib.Path(path).name}]({rel})"


def evaluate(ctx, claim, src=None):
    """One table row for a claim (and a kernels source); anything missing gives "not yet reproduced"."""
    base = {k: claim[k] for k in ("where", "claim", "paper")}
    if src is not None:
        base["claim"] += f" (`{src.name}`)"
    if claim["ours"] is None:
        return dict(base, ours="–", verdict="not yet reproduced", why=claim["needs"], link="")
    try:
        r = claim["ours"](ctx, src) if src is not None else claim["ours"](ctx)
    except Exception as e:  # noqa: BLE001 -- any unreadable file or key makes the row "not yet reproduced"
        why = claim["needs"] if claim["needs"].startswith("needs") else f"needs {claim['needs']}"
        file = f"{src.path.name} " if src is not None else ""
        what = str(e) if isinstance(e, Missing) else f"{file}unreadable: {type(e).__name__} {e}"
        return dict(base, ours="–", verdict="not yet reproduced", why=f"{why} ({what})", link="")
    return dict(base, ours=r["ours"], verdict=r["verdict"], why=r["why"], link=ctx.link(r["link"]))


def rows(ctx):
    out, sources = [], kernel_sources(ctx.results)
    for c in CLAIMS:
        if not c.get("per_kernels"):
            out.append(evaluate(ctx, c))
        elif sources:
            out += [evaluate(ctx, c, k) for k in sources]
        else:
            out.append(evaluate(ctx, dict(c, ours=None)))
    return out


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def method_check(ctx):
    """The histogram fit's recovery of the paper's kernels from synthetic data (a check of our method)."""
    try:
        rows_ = md_table(ctx.results / "histogram-fit.md", "parameter", needs=("within 2 SE",))
    except Exception:  # noqa: BLE001
        return None
    got = ", ".join(f"{r['parameter']} {r['within 2 SE']}" for r in rows_)
    return (f"- Method check, not a claim of the paper: fitted back through the PBM from synthetic histograms made with "
            f"the paper's kernels, each parameter falls within 2 SE of its truth in {got} seeds "
            f"({ctx.link(ctx.results / 'histogram-fit.md')}).")


def intro():
    return [
        "# The paper's claims against needlebreak's numbers", "",
        "Every quantitative claim of Kumar, Ketterhagen, Sarkar, Curtis and Wassgren, *Breakage modeling of "
        "needle-shaped particles using the discrete element method*, Chem. Eng. Sci.: X 3 (2019) 100027 "
        "(Figs. 3, 5–7, 9–21, Tables 1, 4, 5), beside what this repository has measured: one row per claim, "
        "and per source of kernels for the kernel claims. Generated, not edited by hand: "
        f"`{COMMAND}` reads our numbers from the committed results files and scenes linked in the last column. "
        "Verdicts are stated against the seed-to-seed spread where there is one (agrees: within "
        f"{K:g} spreads, the sd over seeds or the fit's standard error, plus half a unit of the paper's last "
        f"printed digit), otherwise within {100 * REL:g} % of the paper's value; claims not measured yet stay in "
        "the table with what they need.", "",
        "| where | claim | paper | ours | verdict | explanation | source |",
        "|---|---|---|---|---|---|---|",
    ]


def notes(ctx):
    sources = ", ".join(s.label() for s in kernel_sources(ctx.results)) or "none"
    out = [
        "## Notes", "",
        "- Kernel rows (Figs. 9c, 18, 20) come one per `bench/results/paper-kernels-NAME.json` (written by "
        "`bench/paper/kernel_study.py`) and, while there is no `paper-kernels-default.json`, from the latest "
        f"default-scene run in `HISTORY.md`; here: {sources}. Their ± is the fit's standard error, which does "
        "not cover the spread between trajectories of one small scene (the span over HISTORY.md's runs is "
        "given where known).",
        "- p: the likelihood fit is of the rate per unit W, which falls as W grows (as Fig. 9c says breakage "
        "does); the paper's Eq. 12 read as cumulative breaks since breakage began turns a rate W^p into W^(p+1) "
        "(a synthetic oracle shows the shift), so the paper's +0.5 is what that reading gives from data whose "
        "rate falls as W^-0.5.",
        "- W = ω t σ_lid/σ_Y with ω in rad/s; the paper does not state the unit (rpm would make W 9.55× larger), "
        "nor ω and σ_lid of its base case (45 rpm and 219 Pa assumed).",
        "- Fig. 15's text says the mean AR *increases* with E/σ_Y; its next sentence, the abstract and the "
        "conclusions say breakage increases, which is the claim listed. Table 5's lengths and diameters read "
        "\"·10^3 m\"; 10^-3 m is meant.",
        "- Fig. 3's row reads the oracle's tolerance from the test source; the page does not run the test.",
    ]
    check = method_check(ctx)
    return out + ([check] if check else [])


def page(ctx):
    table = rows(ctx)
    counts = {v: sum(r["verdict"] == v for r in table) for v in VERDICTS}
    lines = intro()
    columns = ("where", "claim", "paper", "ours", "verdict", "why", "link")
    lines += ["| " + " | ".join(cell(r[k]) for k in columns) + " |" for r in table]
    lines += ["", f"{len(table)} rows: " + ", ".join(f"{counts[v]} {v}" for v in VERDICTS) + ".", ""]
    return "\n".join(lines + notes(ctx)) + "\n", counts


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "bench" / "results"), help="folder of the results files")
    ap.add_argument("--out", default=str(ROOT / "docs" / "paper-comparison.md"), help="the page to write")
    args = ap.parse_args()
    ctx = Ctx(pathlib.Path(args.results), pathlib.Path(args.out))
    text, counts = page(ctx)
    ctx.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = ctx.out.with_name(ctx.out.name + ".partial")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(ctx.out)
    print(f"{ctx.out}: " + ", ".join(f"{n} {v}" for v, n in counts.items()))


if __name__ == "__main__":
    main()
