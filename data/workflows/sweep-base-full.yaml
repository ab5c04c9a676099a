# The shipped full-size base case (data/scenes/agitation-cell.json: Table 4 cell, 16,200 needles
# mono AR 10, 2 revolutions to steady then 10 with breakage) in three seeds, so that its kernels
# (paper Figs. 9c, 10, 18, 20, 21a; bench/results/paper-kernels-full-mono.md) are stated against
# the seed-to-seed spread. About 37 minutes a seed on 2 cores (1 h 50 min for the three):
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-base-full.yaml
# then bench/paper/kernel_study.py --dem run/sweep-base-full/s{1,2,3}/dem.h5
#   --report run/sweep-base-full/s{1,2,3}/report/summary.json --name full-mono.
description: "The full-size base case (mono AR 10, 16,200 needles), three seeds"
base_scene: data/scenes/agitation-cell.json
out: run/sweep-base-full
band_members: 50
band_seed: 1
threads: 2
dem_flags: "--no-frames"
variants:
  s1:
    label: "mono AR 10, 16,200 needles, seed 1"
    set: {}
  s2:
    label: "mono AR 10, 16,200 needles, seed 2"
    set: {/seed: 2}
  s3:
    label: "mono AR 10, 16,200 needles, seed 3"
    set: {/seed: 3}
families:
  seeds:
    title: "the full-size base case, three seeds"
    variants: [s1, s2, s3]
