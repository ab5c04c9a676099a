#!/usr/bin/env python3
"""Two kernel studies of the same seeds side by side (kernel_study.py's JSON, one per build):
each quantity's mean ± sd between seeds in both, and the difference in units of its standard
error, sqrt(sd_a^2/n_a + sd_b^2/n_b), so that a change of the code is judged against the seed
spread. A study of one run has no spread of its own: it is given the other study's sd.

  /usr/bin/python3 bench/paper/compare_studies.py --a OLD.json --b NEW.json [--label-a A --label-b B]
"""
import argparse
import json
import math


def rows(study):
    """name -> (mean, sd, the runs' values), leaving out runs without the value (a failed fit: None)."""
    return {name: (mean, sd, [v for v in runs if v is not None]) for name, mean, sd, runs in study["summary"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a", required=True, help="kernel_study.py JSON of the first build")
    ap.add_argument("--b", required=True, help="kernel_study.py JSON of the second build")
    ap.add_argument("--label-a", default="a")
    ap.add_argument("--label-b", default="b")
    args = ap.parse_args()
    a, b = (rows(json.load(open(p))) for p in (args.a, args.b))
    print(f"| quantity | {args.label_a} | {args.label_b} | difference / its standard error |")
    print("|---|---|---|---|")
    for name, (ma, sa, ra) in a.items():
        if name not in b or ma is None or b[name][0] is None:
            continue
        mb, sb, rb = b[name]
        sa, sb = (sb if len(ra) == 1 else sa), (sa if len(rb) == 1 else sb)
        if sa is None or sb is None:  # one run on each side: no spread to judge by
            continue
        se = math.sqrt(sa * sa / len(ra) + sb * sb / len(rb))
        z = f"{(mb - ma) / se:+.1f}" if se > 0 else "–"
        one = lambda m, s, r: f"{m:.3g}" if len(r) == 1 else f"{m:.3g} ± {s:.2g}"  # noqa: E731
        print(f"| {name} | {one(ma, sa, ra)} | {one(mb, sb, rb)} | {z} |")


if __name__ == "__main__":
    main()
