#!/usr/bin/env python3
"""Paper Fig. 9 over seeds: the fig9.json of bench/paper/fig9_maps.py for each seed of one case,
gathered into one results file, so that the claims (smaller particles and more breaks in front of
the blades, more breaks at 20 D than at 4 D, most breaks in the first revolution) are stated for
every seed and with the spread between them.

  /usr/bin/python3 bench/paper/fig9_seeds.py --fig9 S1/fig9.json --fig9 S2/fig9.json ... \\
      --label "the full-size section 5.5 case" --out bench/results/paper-fig9-full

writes OUT.json (the first seed's maps and counts at the top, as a one-run file has them, and every
seed's under "seeds"), OUT.md (the tables) and OUT.png (the first seed's figure, copied).
"""
import argparse
import json
import math
import pathlib
import shlex
import shutil
import sys

FRONT = "breaks within 30° in front of a blade"


def summary(m):
    """One map's summary numbers (fig9_maps.py's "summary"), without its grid of values."""
    return {"quantity": m["quantity"], "height_D": m["slab"]["height_D"], "revolution": m["revolution"], **m["summary"]}


def read(path):
    try:
        d = json.loads(pathlib.Path(path).read_text())
        scene = pathlib.Path(d["run"]) / "scene.json"  # the run's own copy of its scene names its seed
        seed = json.loads(scene.read_text()).get("seed") if scene.is_file() else None
        return {"run": d["run"], "seed": seed, "command": d["command_line"],
                "breaks_per_revolution": d["breaks_per_revolution"], "maps": [summary(m) for m in d["maps"]]}
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"{path}: not a fig9.json of bench/paper/fig9_maps.py ({type(e).__name__}: {e})", file=sys.stderr)
        sys.exit(2)


def mean_sd(v):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return m, sd


def slab_counts(seed):
    """The breaks per revolution in the upper slab and the lower one (fig9_maps.py --heights, upper first)."""
    per = seed["breaks_per_revolution"]
    return per["slabs"][0], per["slabs"][1]


def heights(seed):
    return [f"{h:g} D" for h in seed["breaks_per_revolution"]["heights_D"]]


def percent(x):
    return "–" if x is None else f"{100 * x:.0f} %"  # None: no break in that map


def markdown(seeds, label, command, stem):
    over = f"over {len(seeds)} seeds" if len(seeds) > 1 else "in one run"
    lines = [f"# Paper Fig. 9 {over}: {label}", "", f"`{command}`", "",
             "Each seed's maps: `bench/paper/fig9_maps.py --ar-source frames` on that seed's run (its command below). "
             f"The figure is the first seed's. Slabs {' and '.join(heights(seeds[0]))} above the base, 2 D thick, of equal volume.", ""]
    for k, s in enumerate(seeds, 1):
        lines.append(f"- seed {s['seed'] or k}: `{s['command']}`")
    lines += ["", "## Mean AR in front of a blade / elsewhere, and where the breaks fall", "",
              "| seed | slab, revolution | mean AR front / elsewhere | breaks in the revolution before | "
              "in front of a blade (17 % if uniform) | at the wall (33 %) |", "|---|---|---|---|---|---|"]
    for k, s in enumerate(seeds, 1):
        ar = {(m["height_D"], m["revolution"]): m for m in s["maps"] if m["quantity"] == "mean_aspect_ratio"}
        for m in (m for m in s["maps"] if m["quantity"] != "mean_aspect_ratio"):
            a = ar[(m["height_D"], m["revolution"])]
            lines.append(f"| {s['seed'] or k} | {m['height_D']:g} D, {m['revolution']:g} | {a['mean_ar_front']:.2f} / "
                         f"{a['mean_ar_not_front']:.2f} | {m['events']} | {percent(m['front_fraction'])} | "
                         f"{percent(m['wall_fraction'])} |")
    n = len(seeds[0]["breaks_per_revolution"]["all"])
    lines += ["", "## Breaks in each revolution of the breakage phase", "",
              "| seed, where | " + " | ".join(str(r) for r in range(1, n + 1)) + " |", "|---|" + "---|" * n]
    for k, s in enumerate(seeds, 1):
        up, low = slab_counts(s)
        upper, lower = heights(s)
        for name, row in (("whole cell", s["breaks_per_revolution"]["all"]), (f"slab at {upper}", up), (f"slab at {lower}", low)):
            lines.append(f"| {s['seed'] or k}, {name} | " + " | ".join(f"{x:,}" for x in row) + " |")
    ratios = [sum(up[1:]) / max(1, sum(low[1:])) for up, low in map(slab_counts, seeds)]
    first = [s["breaks_per_revolution"]["all"][0] / sum(s["breaks_per_revolution"]["all"]) for s in seeds]
    r_m, r_sd = mean_sd(ratios)
    f_m, f_sd = mean_sd(first)
    several = len(seeds) > 1
    lines += ["", "## Over the seeds" if several else "## In sum", "",
              f"- Breaks at {heights(seeds[0])[0]} over breaks at {heights(seeds[0])[1]}, revolutions 2-{n}: " + ", ".join(f"{r:.2f}" for r in ratios)
              + (f" (mean {r_m:.2f} ± {r_sd:.2f})" if several else "") + "; in revolution 1: "
              + ", ".join(f"{u[0]} / {lo[0]}" for u, lo in map(slab_counts, seeds)) + ".",
              "- Share of the breaks in the first revolution: " + ", ".join(f"{100 * f:.0f} %" for f in first)
              + (f" (mean {100 * f_m:.0f} ± {100 * f_sd:.0f} %)" if several else "") + ".", "",
              f"![Fig. 9, first seed]({stem}.png)", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fig9", action="append", required=True, help="a seed's fig9.json (fig9_maps.py); repeat, seed order")
    ap.add_argument("--label", required=True, help="the case, for the page's title and the comparison rows")
    ap.add_argument("--out", required=True, help="stem of OUT.json, OUT.md, OUT.png")
    args = ap.parse_args()
    seeds = [read(p) for p in args.fig9]
    out = pathlib.Path(args.out)
    png = pathlib.Path(args.fig9[0]).with_name("fig9.png")
    if not png.is_file():
        print(f"{png}: missing (fig9_maps.py writes it beside fig9.json)", file=sys.stderr)
        sys.exit(2)
    command = "/usr/bin/python3 " + shlex.join(sys.argv)
    doc = {"command": command, "run": args.label, "breaks_per_revolution": seeds[0]["breaks_per_revolution"],
           "maps": seeds[0]["maps"], "seeds": seeds}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".json.part")  # written whole, then renamed: never a half file
    tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    tmp.replace(out.with_suffix(".json"))
    shutil.copyfile(png, out.with_suffix(".png"))
    out.with_suffix(".md").write_text(markdown(seeds, args.label, command, out.name))
    print(out.with_suffix(".md").read_text())


if __name__ == "__main__":
    main()
