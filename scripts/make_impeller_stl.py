#!/usr/bin/env python3
"""Writes the agitation-cell impeller of the paper (Table 4): two vertical flat blades on
opposite sides of the shaft, as zero-thickness rectangles (particles meet either face), in an
ASCII STL. Usage: make_impeller_stl.py OUT.stl [--cell-radius 0.1] [--shaft-radius 0.01]
[--height 0.025] [--clearance 0.002] [--gap 0.003]  (all in metres)."""
import argparse

ap = argparse.ArgumentParser(description=__doc__)
ap.add_argument("out")
ap.add_argument("--cell-radius", type=float, default=0.1)
ap.add_argument("--shaft-radius", type=float, default=0.01)
ap.add_argument("--height", type=float, default=0.025, help="blade height B")
ap.add_argument("--clearance", type=float, default=0.002, help="gap between the floor and the blades")
ap.add_argument("--gap", type=float, default=0.003, help="gap between the blade tips and the cylinder")
a = ap.parse_args()
r0, r1, z0, z1 = a.shaft_radius, a.cell_radius - a.gap, a.clearance, a.clearance + a.height
tris = []
for sign in (1, -1):  # the two blades, in the x-z plane on either side of the shaft
    p = [(sign * r0, 0, z0), (sign * r1, 0, z0), (sign * r1, 0, z1), (sign * r0, 0, z1)]
    tris += [(p[0], p[1], p[2]), (p[0], p[2], p[3])]
with open(a.out, "w") as f:
    f.write("solid impeller\n")
    for t in tris:
        f.write(" facet normal 0 1 0\n  outer loop\n")
        for v in t:
            f.write("   vertex %.9g %.9g %.9g\n" % v)
        f.write("  endloop\n endfacet\n")
    f.write("endsolid impeller\n")
