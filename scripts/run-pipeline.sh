#!/usr/bin/env bash
# The pipeline on one scene: DEM with breakage -> kernel extraction -> PBM to long times.
# Usage: scripts/run-pipeline.sh [SCENE.json] [OUT_FOLDER] [BUILD_FOLDER]
#   defaults: data/scenes/agitation-cell-small.json, run/pipeline, build
# Each stage writes its file atomically, so an interrupted pipeline leaves only complete files;
# rerunning starts from the DEM again (remove nothing by hand).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scene=${1:-$root/data/scenes/agitation-cell-small.json}
out=${2:-run/pipeline}
build=${3:-$root/build}
mkdir -p "$out"
echo "== needle-dem: $scene -> $out/dem.h5"
"$build/dem/needle-dem" run "$scene" -o "$out"
echo "== needle-extract: $out/dem.h5 -> $out/kernels.json"
"$build/coupling/needle-extract" "$out/dem.h5" -o "$out/kernels.json"
echo "== needle-pbm: $out/kernels.json, continuing the DEM's last histogram -> $out/pbm.h5"
cp "$root/data/pbm/continue-dem.json" "$out/pbm-run.json"
"$build/pbm/needle-pbm" run -k "$out/kernels.json" -c "$out/pbm-run.json" -o "$out/pbm.h5"
echo "== done: $out/{dem.h5, frames.pvd, kernels.json, kernels.h5, pbm.h5}"
