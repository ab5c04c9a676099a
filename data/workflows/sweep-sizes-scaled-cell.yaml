# D 3 mm needles in the full-size cell of Table 4 scaled 1.5x as a whole: cell radius 150 mm,
# shaft 15 mm, impeller.stl scaled 1.5 (blades 37.5 mm high, 3 mm above the floor), lid at 930 mm,
# and 16,200 needles, so D_c/L = 10, B/L = 1.25 and gap/D = 1 as for D 2 mm in the full-size cell
# (data/workflows/sweep-sizes-full.yaml). The lid carries the same stress (its servo area and load
# scale with the cell); the fill's end scales as in a bed 1.5x larger under gravity (kinetic
# energy 1.5^4, times 1.5^0.5); g and the impeller's 45 RPM are kept. Of the paper's Table 3 groups
# two differ from D 2 mm's: the Froude number omega^2 D_c / g (0.45 -> 0.68) and the lid's force
# against the bed's weight, sigma_lid D_c^2 / (M_p g) (0.66 -> 0.44); sweep-sizes-similar-cell.yaml
# and sweep-sizes-heavy-cell.yaml keep both or one (bench/paper/fig12_scaled_cell.py). Seeds 2 and
# 3 with data/workflows/sizes-scaled-cell-seed2.yaml, -seed3.yaml:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-scaled-cell.yaml \
#       -- run/sweep-sizes-scaled-cell/d30/dem.h5
# About 13 minutes a seed on 2 cores.
description: "Fig. 12: D 3 mm in the full-size cell scaled 1.5x, g and 45 RPM kept"
base_scene: data/workflows/sizes-full-scene.json
out: run/sweep-sizes-scaled-cell
threads: 2
dem_flags: "--no-frames"
variants:
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (16200 needles), cell and impeller scaled 1.5x"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 16200,
          /particles/0/region/cylinder/radius: 0.149250, /particles/0/region/cylinder/z_max: 0.9,
          /walls/1/radius: 0.15, /walls/2/radius: 0.015, /walls/4/point: [0, 0, 0.93],
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller.stl", "scale": 1.5, "axis_point": [0, 0, 0], "axis": [0, 0, 1]},
          /phases/0/until/kinetic_energy_below: 4.1e-05, /phases/0/until/min_time: 0.367,
          /phases/0/until/max_time: 3.06,
          /phases/1/walls/lid/servo/area: 0.0706858, /phases/1/walls/lid/servo/max_speed: 0.245,
          /phases/1/until/lid_force_reaches: 14.706, /phases/1/until/min_time: 0.49,
          /phases/1/until/max_time: 6.12}
