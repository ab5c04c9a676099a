#!/bin/sh
# Neighbour skin against the cost of an agitated needle bed: the shipped small agitation cell
# (fill, compress, 0.3 revolutions of agitation, no breakage) at three skins, serial.
# Usage (repository root, built): [SKINS="0.0005 0.001"] sh bench/dem/skin_study.sh [build]
#   -> prints the phase wall times (SKINS: the skins to run, m; default 0.0002 0.0005 0.001)
set -e
build=${1:-build}
work=$(mktemp -d)
for sk in ${SKINS:-0.0002 0.0005 0.001}; do
  /usr/bin/python3 - "$sk" "$work" <<'PY'
import json, os, sys
sk, work = float(sys.argv[1]), sys.argv[2]
s = json.load(open("data/scenes/agitation-cell-small.json"))
s["phases"] = s["phases"][:2] + [dict(s["phases"][2], until={"revolutions": 0.3, "max_time": 100})]
s["walls"][3]["stl"] = os.path.abspath("data/meshes/impeller-small.stl")
s["neighbor"] = {"skin": sk}
json.dump(s, open(f"{work}/skin-{sk}.json", "w"))
PY
  "$build/dem/needle-dem" run "$work/skin-$sk.json" -o "$work/out-$sk" --no-frames -t 1 2>&1 | grep "time:"
  /usr/bin/python3 -c "
import h5py; f = h5py.File('$work/out-$sk/dem.h5'); p = f['phases']
print('skin $sk m:', ', '.join(f'{n.decode()} {s} steps {w:.1f} s' for n, s, w in zip(p['name'][:], p['steps'][:], p['wall_seconds'][:])))"
done
rm -rf "$work"
