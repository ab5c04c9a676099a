# Paper Figs. 11b and 12 on the half-size cell: breakable AR 10 needles with the (L, D) pairs of
# Table 5 (D = 2, 2.5, 3 mm), the solid volume of 2,000 needles of D = 2 mm (count ~ 1/D^3),
# their stress recorded. DEM runs only, three seeds (seed 1 here, 2 and 3 with a second
# --configfile, data/workflows/sizes-seed2.yaml and sizes-seed3.yaml, into run/sweep-sizes-s2, -s3):
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes.yaml \
#       -- run/sweep-sizes/d20/dem.h5 run/sweep-sizes/d25/dem.h5 run/sweep-sizes/d30/dem.h5
# then bench/paper/fig11b_12.py --sweep run/sweep-sizes run/sweep-sizes-s2 run/sweep-sizes-s3.
# About 4 minutes a seed on 2 cores.
description: "Figs. 11b and 12: AR 10 needles of three sizes"
base_scene: data/workflows/sizes-scene.json
out: run/sweep-sizes
threads: 2
dem_flags: "--no-frames"
variants:
  d20:
    label: "AR 10, L = 20 mm, D = 2 mm (2000 needles)"
    set: {/particles/0/radius: 0.00100, /particles/0/count: 2000}
  d25:
    label: "AR 10, L = 25 mm, D = 2.5 mm (1024 needles)"
    set: {/particles/0/radius: 0.00125, /particles/0/count: 1024}
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (593 needles)"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 593}
