# Is the blades' gap to the floor the cause of the size gap of data/workflows/sweep-sizes-full.yaml
# (bench/results/paper-fig11b-12.md)? The same full-size family, with the impeller raised for
# D = 2.5 and 3 mm so that its lower edge clears the floor by one diameter, as it does for
# D = 2 mm (impeller.stl: 2 mm); the blades stay 25 mm high. D = 2 mm is the size family's own
# run. Seeds 2 and 3 with data/workflows/sizes-full-gap-seed2.yaml, sizes-full-gap-seed3.yaml:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-full-gap.yaml \
#       -- run/sweep-sizes-full-gap/d25/dem.h5 run/sweep-sizes-full-gap/d30/dem.h5
# then bench/paper/fig11b_12.py ... --full-gap run/sweep-sizes-full-gap ... About 15 minutes a seed on 2 cores.
description: "Figs. 11b and 12 in the full-size cell, the blades' floor gap scaled with D"
base_scene: data/workflows/sizes-full-scene.json
out: run/sweep-sizes-full-gap
threads: 2
dem_flags: "--no-frames"
variants:
  d25:
    label: "AR 10, L = 25 mm, D = 2.5 mm (8294 needles), blades 2.5 mm above the floor"
    set: {/particles/0/radius: 0.00125, /particles/0/count: 8294,
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller.stl", "axis_point": [0, 0, 0], "axis": [0, 0, 1], "offset": [0, 0, 0.0005]}}
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (4800 needles), blades 3 mm above the floor"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 4800,
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller.stl", "axis_point": [0, 0, 0], "axis": [0, 0, 1], "offset": [0, 0, 0.001]}}
