# Is the blades' gap to the floor the cause of the size gap of data/workflows/sweep-sizes.yaml
# (bench/results/paper-fig11b-12.md)? The same half-size family, with the impeller raised for
# D = 2.5 and 3 mm so that its lower edge clears the floor by half a diameter, as it does for
# D = 2 mm (impeller-small.stl: 1 mm); the blades stay 12.5 mm high. D = 2 mm is the size family's
# own run. Three seeds (2 and 3 with data/workflows/sizes-gap-seed2.yaml, sizes-gap-seed3.yaml):
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-gap.yaml \
#       -- run/sweep-sizes-gap/d25/dem.h5 run/sweep-sizes-gap/d30/dem.h5
# then bench/paper/fig11b_12.py ... --gap run/sweep-sizes-gap run/sweep-sizes-gap-s2 run/sweep-sizes-gap-s3.
# About 3 minutes a seed on 2 cores.
description: "Figs. 11b and 12, the blades' floor gap scaled with D: AR 10 needles of three sizes"
base_scene: data/workflows/sizes-scene.json
out: run/sweep-sizes-gap
threads: 2
dem_flags: "--no-frames"
variants:
  d25:
    label: "AR 10, L = 25 mm, D = 2.5 mm (1024 needles), blades 1.25 mm above the floor"
    set: {/particles/0/radius: 0.00125, /particles/0/count: 1024,
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller-small.stl", "axis_point": [0, 0, 0], "axis": [0, 0, 1], "offset": [0, 0, 0.00025]}}
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (593 needles), blades 1.5 mm above the floor"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 593,
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller-small.stl", "axis_point": [0, 0, 0], "axis": [0, 0, 1], "offset": [0, 0, 0.0005]}}
