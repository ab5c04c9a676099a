# The shipped section 5.5 kernel case (data/scenes/agitation-cell-kernels.json: Table 4 cell,
# 16,200 needles D = 2 mm, Gaussian AR 12/2, 2 revolutions to steady then 10 with breakage) in
# three seeds, with its VTP frames, so that its kernels (paper Figs. 9c, 10, 18, 20, 21a;
# bench/results/paper-kernels-full-gaussian.md) and its blade-frame maps (Fig. 9,
# bench/results/paper-fig9-full.md) are stated against the seed-to-seed spread. About 45 minutes
# a seed on 2 cores (2 h 20 min for the three):
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-kernels-full.yaml
# then bench/paper/kernel_study.py --dem run/sweep-kernels-full/s{1,2,3}/dem.h5
#   --report run/sweep-kernels-full/s{1,2,3}/report/summary.json --name full-gaussian, and
# bench/paper/fig9_maps.py --ar-source frames on each seed's folder.
description: "The full-size section 5.5 kernel case (Gaussian AR 12/2, 16,200 needles), three seeds"
base_scene: data/scenes/agitation-cell-kernels.json
out: run/sweep-kernels-full
band_members: 50
band_seed: 1
threads: 2
dem_flags: ""
variants:
  s1:
    label: "Gaussian AR 12/2, 16,200 needles, seed 1"
    set: {}
  s2:
    label: "Gaussian AR 12/2, 16,200 needles, seed 2"
    set: {/seed: 2}
  s3:
    label: "Gaussian AR 12/2, 16,200 needles, seed 3"
    set: {/seed: 3}
families:
  seeds:
    title: "the full-size section 5.5 kernel case, three seeds"
    variants: [s1, s2, s3]
