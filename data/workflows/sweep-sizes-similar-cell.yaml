# D 3 mm needles in the full-size cell of Table 4 scaled 1.5x as a whole, with gravity and the
# impeller's speed scaled too, so that every dimensionless group of the paper's Table 3 equals that
# of D 2 mm in the full-size cell (data/workflows/sweep-sizes-full.yaml): lengths x1.5, g / 1.5
# (6.54 m/s^2), times x1.5 (45 -> 30 RPM), velocities and stresses x1. The Froude number
# omega^2 D_c / g and the lid's force against the bed's weight, sigma_lid D_c^2 / (M_p g), which
# data/workflows/sweep-sizes-scaled-cell.yaml changes, stay those of D 2 mm here. A complete
# similarity: the runs must give D 2 mm's distributions within the seeds' spread, an oracle for
# every length and time in needle-dem (bench/paper/fig12_scaled_cell.py). Seeds 2 and 3 with
# data/workflows/sizes-similar-cell-seed2.yaml, -seed3.yaml:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-similar-cell.yaml \
#       -- run/sweep-sizes-similar-cell/d30/dem.h5
# About 17 minutes a seed on 2 cores.
description: "Fig. 12, complete similarity: D 3 mm in the full-size cell scaled 1.5x, g and RPM scaled"
base_scene: data/workflows/sizes-full-scene.json
out: run/sweep-sizes-similar-cell
threads: 2
dem_flags: "--no-frames"
variants:
  d30:
    label: "AR 10, L = 30 mm, D = 3 mm (16200 needles), cell x1.5, g / 1.5, 30 RPM"
    set: {/particles/0/radius: 0.00150, /particles/0/count: 16200,
          /particles/0/region/cylinder/radius: 0.149250, /particles/0/region/cylinder/z_max: 0.9,
          /walls/1/radius: 0.15, /walls/2/radius: 0.015, /walls/4/point: [0, 0, 0.93],
          /walls/3: {"name": "impeller", "type": "mesh", "material": "impeller", "role": "impeller", "stl": "../meshes/impeller.stl", "scale": 1.5, "axis_point": [0, 0, 0], "axis": [0, 0, 1]},
          /gravity: [0, 0, -6.54],
          /phases/0/until/kinetic_energy_below: 2.73e-05, /phases/0/until/min_time: 0.45,
          /phases/0/until/max_time: 3.75,
          /phases/1/walls/lid/servo/area: 0.0706858,
          /phases/1/until/lid_force_reaches: 14.706, /phases/1/until/min_time: 0.6,
          /phases/1/until/max_time: 7.5,
          /phases/2/walls/impeller/rotate/rpm: 30}
