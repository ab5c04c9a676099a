# The section 5.5 kernel case (data/scenes/agitation-cell-kernels.json) with the paper's protocol:
# the compress phase lasts until the lid force reaches 95 % of sigma_lid times the lid's area (not
# 0.4 s, after which the lid reaches its load only 0.25 revolutions before breakage begins), then
# the scene's two revolutions to steady and ten with breakage. Does loading the bed first change
# the full-size kernels, as it did not on the half-size Gaussian bed (data/workflows/sweep-loaded.yaml,
# bench/results/paper-lid-protocol.md)? About 50 minutes a seed on 2 cores:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-kernels-loaded.yaml \
#       -- run/sweep-kernels-loaded/s1/dem.h5
# then bench/paper/kernel_study.py --variant on it and bench/paper/compare_studies.py against the
# shipped protocol's seeds.
description: "The section 5.5 kernel case with the bed loaded and steady before breakage"
base_scene: data/scenes/agitation-cell-kernels.json
out: run/sweep-kernels-loaded
threads: 2
dem_flags: "--no-frames"
set_all:
  /phases/1:
    name: compress
    walls: {lid: {servo: {stress: 219.0, area: 0.031415926535897934, max_speed: 0.2}}}
    until: {lid_force_reaches: 6.536, min_time: 0.4, max_time: 5.0}
    check_every: 50
variants:
  s1:
    label: "Gaussian AR 12/2, 16,200 needles, seed 1, loaded before agitation, 2 + 10 revolutions"
    set: {}
  s2:
    label: "Gaussian AR 12/2, 16,200 needles, seed 2, loaded before agitation, 2 + 10 revolutions"
    set: {/seed: 2}
