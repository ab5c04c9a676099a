# Paper Fig. 11a on the half-size cell: the time-averaged distribution of the particles' largest
# internal stress over sigma_Y for unbreakable needles of AR 4, 6, 8, 10, each with the three
# (L, D) pairs of Table 5 (D = 2, 2.5, 3 mm), the solid volume kept that of 2,000 needles of AR 10,
# D = 2 mm (count ~ 1/(AR D^3)); and seeds 2 and 3 of two of them for the seed spread. The
# DEM runs only (the needles do not break, so there are no kernels to extract):
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-stress.yaml \
#       $(for v in VARIANTS; do echo run/sweep-stress/$v/dem.h5; done)
# then bench/paper/fig11_stress.py --sweep run/sweep-stress. About 25 minutes on 2 cores.
description: "Fig. 11a: unbreakable needles' stress by AR and (L, D)"
base_scene: data/workflows/stress-scene.json
out: run/sweep-stress
threads: 2
dem_flags: "--no-frames"
variants:
  ar4-d20:
    label: "AR 4, L = 8 mm, D = 2 mm (5000 needles)"
    set: {/particles/0/aspect_ratio: 4.0, /particles/0/radius: 0.00100, /particles/0/count: 5000}
  ar4-d25:
    label: "AR 4, L = 10 mm, D = 2.5 mm (2560 needles)"
    set: {/particles/0/aspect_ratio: 4.0, /particles/0/radius: 0.00125, /particles/0/count: 2560}
  ar4-d30:
    label: "AR 4, L = 12 mm, D = 3 mm (1481 needles)"
    set: {/particles/0/aspect_ratio: 4.0, /particles/0/radius: 0.00150, /particles/0/count: 1481}
  ar6-d20:
    label: "AR 6, L = 12 mm, D = 2 mm (3333 needles)"
    set: {/particles/0/aspect_ratio: 6.0, /particles/0/radius: 0.00100, /particles/0/count: 3333}
  ar6-d25:
    label: "AR 6, L = 15 mm, D = 2.5 mm (1707 needles)"
    set: {/particles/0/aspect_ratio: 6.0, /particles/0/radius: 0.00125, /particles/0/count: 1707}
  ar6-d30:
    label: "AR 6, L = 18 mm, D = 3 mm (988 needles)"
    set: {/particles/0/aspect_ratio: 6.0, /particles/0/radius: 0.00150, /particles/0/count: 988}
  ar8-d20:
    label: "AR 8, L = 16 mm, D = 2 mm (2500 needles)"
    set: {/particles/0/aspect_ratio: 8.0, /particles/0/radius: 0.00100, /particles/0/count: 2500}
  ar8-d25:
    label: "AR 8, L = 20 mm, D = 2.5 mm (1280 needles)"
    set: {/particles/0/aspect_ratio: 8.0, /particles/0/radius: 0.00125, /particles/0/count: 1280}
  ar8-d30:
    label: "AR 8, L = 24 mm, D = 3 mm (741 needles)"
    set: {/particles/0/aspect_ratio: 8.0, /particles/0/radius: 0.00150, /particles/0/count: 741}
  ar10-d20:
    label: "AR 10, L = 20 mm, D = 2 mm (2000 needles)"
    set: {/particles/0/aspect_ratio: 10.0, /particles/0/radius: 0.00100, /particles/0/count: 2000}
  ar10-d25:
    label: "AR 10, L = 25 mm, D = 2.5 mm (1024 needles)"
    set: {/particles/0/aspect_ratio: 10.0, /particles/0/radius: 0.00125, /particles/0/count: 1024}
  ar10-d30:
    label: "AR 10, L = 30 mm, D = 3 mm (593 needles)"
    set: {/particles/0/aspect_ratio: 10.0, /particles/0/radius: 0.00150, /particles/0/count: 593}
  ar10-d20-s2:
    label: "AR 10, L = 20 mm, D = 2 mm, seed 2"
    set: {/particles/0/aspect_ratio: 10.0, /particles/0/radius: 0.00100, /particles/0/count: 2000, /seed: 2}
  ar10-d20-s3:
    label: "AR 10, L = 20 mm, D = 2 mm, seed 3"
    set: {/particles/0/aspect_ratio: 10.0, /particles/0/radius: 0.00100, /particles/0/count: 2000, /seed: 3}
  ar4-d20-s2:
    label: "AR 4, L = 8 mm, D = 2 mm, seed 2"
    set: {/particles/0/aspect_ratio: 4.0, /particles/0/radius: 0.00100, /particles/0/count: 5000, /seed: 2}
  ar4-d20-s3:
    label: "AR 4, L = 8 mm, D = 2 mm, seed 3"
    set: {/particles/0/aspect_ratio: 4.0, /particles/0/radius: 0.00100, /particles/0/count: 5000, /seed: 3}
