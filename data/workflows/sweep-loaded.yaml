# Whether the lid's arrival makes the burst of breaks when breakage begins, and the falling rate:
# the default scene (data/scenes/agitation-cell-small.json, mono AR 10) and its Gaussian AR 12/2
# bed (section 5.5's start) with the paper's protocol, the bed under the full lid load before
# agitation begins (the compress phase lasts until the lid force reaches 95 % of sigma_lid times
# the lid's area, not 0.4 s) and two revolutions to steady (not one), three seeds each. In the
# shipped scenes the lid reaches its load only 0.4 revolutions (half-size cell) or 0.25
# (full-size section 5.5 case) before breakage begins. About 25 minutes with --cores 2:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-loaded.yaml \
#       -- run/sweep-loaded/{mono,gauss}-s{1,2,3}/dem.h5
# then bench/paper/kernel_study.py --variant on each bed's three runs, and
# bench/paper/compare_studies.py against run/sweep-handover/{mono,gauss}-s{1,2,3}
# (bench/results/paper-lid-protocol.md).
description: "The default scene with the bed loaded and steady before breakage"
base_scene: data/scenes/agitation-cell-small.json
out: run/sweep-loaded
band_members: 50
band_seed: 1
threads: 2
dem_flags: "--no-frames"
set_all:
  /phases/1:
    name: compress
    walls: {lid: {servo: {stress: 219.0, area: 0.007853981633974483, max_speed: 0.2}}}
    until: {lid_force_reaches: 1.634, min_time: 0.4, max_time: 5.0}
    check_every: 50
  /phases/2/until/revolutions: 2
variants:
  mono-s1:
    label: "mono AR 10, seed 1, loaded before agitation, 2 + 3 revolutions"
    set: {}
  mono-s2:
    label: "mono AR 10, seed 2, loaded before agitation, 2 + 3 revolutions"
    set: {/seed: 2}
  mono-s3:
    label: "mono AR 10, seed 3, loaded before agitation, 2 + 3 revolutions"
    set: {/seed: 3}
  gauss-s1:
    label: "Gaussian AR 12/2, seed 1, loaded before agitation, 2 + 3 revolutions"
    set: &gauss
      /particles/0/aspect_ratio: {form: gaussian, mean: 12.0, sd: 2.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  gauss-s2:
    label: "Gaussian AR 12/2, seed 2, loaded before agitation, 2 + 3 revolutions"
    set: {<<: *gauss, /seed: 2}
  gauss-s3:
    label: "Gaussian AR 12/2, seed 3, loaded before agitation, 2 + 3 revolutions"
    set: {<<: *gauss, /seed: 3}
