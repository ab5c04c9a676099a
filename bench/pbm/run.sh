#!/usr/bin/env bash
# Runs the PBM accuracy-cost benchmark and its SciPy peer and writes
# bench/results/pbm-accuracy-cost.md. Usage (from the repository root, after building):
#   bench/pbm/run.sh [build-dir]
# The SciPy peer needs Debian's python3-scipy python3-h5py python3-numpy.
set -euo pipefail
build=${1:-build}
out=bench/results/pbm-accuracy-cost.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
{
  echo "# PBM accuracy and cost"
  echo
  echo "Produced by \`bench/pbm/run.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')),"
  echo "code $(git describe --always --dirty 2>/dev/null || echo unknown). Wall times are medians of repeated solves in one process."
  echo
  echo "Commands:"
  echo
  echo "    $build/bench/needle-bench-pbm --csv \$tmp/ours.csv --peer-h5 \$tmp/peer.h5"
  echo "    /usr/bin/python3 bench/pbm/scipy_peer.py \$tmp/peer.h5 \$tmp/ours.csv --jac analytic"
  echo "    /usr/bin/python3 bench/pbm/scipy_peer.py \$tmp/peer.h5 \$tmp/ours.csv --jac numerical"
  echo "    $build/bench/needle-bench-pbm --classes 100,400 --rtols 1e-4,1e-6 --solvers triangular,dense,klu --skip-ziff-mcgrady"
  echo
  echo "This host is noisy (bench/liggghts/README.md measured 30 % between identical runs): compare rows"
  echo "of one table, and read the SciPy ratios as +-30 %."
  echo
  "$build/bench/needle-bench-pbm" --csv "$tmp/ours.csv" --peer-h5 "$tmp/peer.h5" --solvers triangular
  echo
  echo "## (c) SciPy solve_ivp(BDF) on the same discrete systems, at equal error"
  echo
  echo "For each SciPy run: needle-pbm's fastest rtol from (a) whose error is no larger, and the ratio of wall times."
  echo
  /usr/bin/python3 bench/pbm/scipy_peer.py "$tmp/peer.h5" "$tmp/ours.csv" --rtols 1e-3,1e-4,1e-6 --jac analytic
  echo
  /usr/bin/python3 bench/pbm/scipy_peer.py "$tmp/peer.h5" "$tmp/ours.csv" --rtols 1e-3,1e-4,1e-6 --jac numerical
  echo
  echo "## (d) The linear solvers on 100 and 400 classes (SUNDIALS dense LU and KLU against the triangular solver)"
  echo
  "$build/bench/needle-bench-pbm" --classes 100,400 --rtols 1e-4,1e-6 --solvers triangular,dense,klu --skip-ziff-mcgrady | sed -n '/^| classes/,$p'
} > "$tmp/report.md"
mv "$tmp/report.md" "$out"
echo "wrote $out"
