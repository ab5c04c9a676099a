# The paper's initial-distribution families (Figs. 14 and 19) on the half-size cell: Gaussian
# initial AR of mean 8, 10, 12 (sd 2) and of sd 1, 1.5, 2 (mean 10); three seeds (seed 1 here, 2
# and 3 with a second --configfile, data/workflows/initial-seed2.yaml and initial-seed3.yaml, into
# run/sweep-initial-s2, -s3). The DEM runs and their kernels, per seed:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-initial.yaml \
#       -- run/sweep-initial/{m8,m10,m12,sd1,sd15}/kernels.h5
# then bench/paper/fig14_19.py --sweep run/sweep-initial run/sweep-initial-s2 run/sweep-initial-s3.
# About 15 minutes a seed on 2 cores.
description: "Figs. 14 and 19: Gaussian initial distributions of AR"
base_scene: data/scenes/agitation-cell-small.json
out: run/sweep-initial
band_members: 50
band_seed: 1
threads: 2
dem_flags: "--no-frames"
variants:
  m8:
    label: "Gaussian AR, mean 8, sd 2"
    set:
      /particles/0/aspect_ratio: {form: gaussian, mean: 8.0, sd: 2.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  m10:
    label: "Gaussian AR, mean 10, sd 2"
    set:
      /particles/0/aspect_ratio: {form: gaussian, mean: 10.0, sd: 2.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  m12:
    label: "Gaussian AR, mean 12, sd 2"
    set:
      /particles/0/aspect_ratio: {form: gaussian, mean: 12.0, sd: 2.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  sd1:
    label: "Gaussian AR, mean 10, sd 1"
    set:
      /particles/0/aspect_ratio: {form: gaussian, mean: 10.0, sd: 1.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  sd15:
    label: "Gaussian AR, mean 10, sd 1.5"
    set:
      /particles/0/aspect_ratio: {form: gaussian, mean: 10.0, sd: 1.5, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
families:
  mean:
    title: "initial mean 8, 10, 12, sd 2 (cf. paper Figs. 14a, 19a)"
    variants: [m8, m10, m12]
  sd:
    title: "initial sd 1, 1.5, 2, mean 10 (cf. paper Figs. 14b, 19b)"
    variants: [sd1, sd15, m10]
