# Paper Figs. 11b and 12 in the full-size cell of Table 4 (data/workflows/sizes-full-scene.json): the
# family of data/workflows/sweep-sizes.yaml (breakable AR 10, D = 2, 2.5, 3 mm, count ~ 1/D^3 at
# the solid volume of 16,200 needles of D = 2 mm, stress recorded) with the same phases as the
# half-size family (compressed until the lid is loaded, two revolutions to steady, three with
# breakage), so the two cells differ only in size. DEM runs only; seeds 2 and 3 with
# data/workflows/sizes-full-seed2.yaml and sizes-full-seed3.yaml:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-full.yaml \
#       -- run/sweep-sizes-full/d20/dem.h5 run/sweep-sizes-full/d25/dem.h5 run/sweep-sizes-full/d30/dem.h5
# then bench/paper/fig11b_12.py --sweep run/sweep-sizes-full ... About 45 minutes a seed on 2 cores.
description: "Figs. 11b and 12 in the full-size cell: AR 10 needles of three sizes"
base_scene: data/workflows/sizes-full-scene.json
out: run/sweep-sizes-full
threads: 2
dem_flags: "--no-frames"
variants:
  d20:
    label: "AR 10, L = 20 mm, D = 2 mm (16200 needles)"
    set: {/particles/0/radius: 0.00100, /particles/0/count: 16200}
  d25:
    label: "AR 10, L = 25 mm, D = 2.5 mm (8294 needles)"
    set: {/particles/0/radius: 0.00125, /particles/0/count: 8294}
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (4800 needles)"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 4800}
