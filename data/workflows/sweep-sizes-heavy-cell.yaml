# D 3 mm needles in the full-size cell of Table 4 scaled 1.5x as a whole (as
# data/workflows/sweep-sizes-scaled-cell.yaml), gravity kept and the impeller slowed to 36.74 RPM
# so that the Froude number omega^2 D_c / g stays that of D 2 mm in the full-size cell. Of the
# paper's Table 3 groups only the lid's force against the bed's weight, sigma_lid D_c^2 / (M_p g),
# differs from D 2 mm's (0.66 -> 0.44): against sweep-sizes-similar-cell.yaml it isolates that
# group, against sweep-sizes-scaled-cell.yaml the Froude number (bench/paper/fig12_scaled_cell.py).
# Seeds 2 and 3 with data/workflows/sizes-heavy-cell-seed2.yaml, -seed3.yaml:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-heavy-cell.yaml \
#       -- run/sweep-sizes-heavy-cell/d30/dem.h5
# About 14 minutes a seed on 2 cores.
description: "Fig. 12: D 3 mm in the full-size cell scaled 1.5x, g kept, the Froude number kept"
base_scene: data/workflows/sizes-full-scene.json
out: run/sweep-sizes-heavy-cell
threads: 2
dem_flags: "--no-frames"
variants:
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (16200 needles), cell x1.5, 36.74 RPM (Froude number kept)"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 16200,
          /particles/0/region/cylinder/radius: 0.149250, /particles/0/region/cylinder/z_max: 0.9,
          /walls/1/radius: 0.15, /walls/2/radius: 0.015, /walls/4/point: [0, 0, 0.93],
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller.stl", "scale": 1.5, "axis_point": [0, 0, 0], "axis": [0, 0, 1]},
          /phases/0/until/kinetic_energy_below: 4.1e-05, /phases/0/until/min_time: 0.367,
          /phases/0/until/max_time: 3.06,
          /phases/1/walls/lid/servo/area: 0.0706858, /phases/1/walls/lid/servo/max_speed: 0.245,
          /phases/1/until/lid_force_reaches: 14.706, /phases/1/until/min_time: 0.49,
          /phases/1/until/max_time: 6.12,
          /phases/2/walls/impeller/rotate/rpm: 36.74}
