# What moves the extracted kernels (the paper's studies, item 3), on the half-size agitation cell
# (data/scenes/agitation-cell-small.json: 2,000 needles, 1 + 3 revolutions): the initial
# distribution (mono AR 10 against section 5.5's Gaussian AR 12/2), three seeds of each, and on
# the Gaussian bed the break-test interval (every step against every 8) and the plane spacing
# (D against R). About 25 minutes with --cores 2:
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-kernels.yaml
# then, per variant, bench/paper/kernel_study.py on run/sweep-kernels/<variant>/dem.h5.
description: "What moves the kernels: initial distribution, seeds, break-test interval, plane spacing"
base_scene: data/scenes/agitation-cell-small.json
out: run/sweep-kernels
band_members: 50
band_seed: 1
threads: 2
dem_flags: "--no-frames"
variants:
  mono-s1:
    label: "mono AR 10, seed 1"
    set: {}
  mono-s2:
    label: "mono AR 10, seed 2"
    set: {/seed: 2}
  mono-s3:
    label: "mono AR 10, seed 3"
    set: {/seed: 3}
  gauss-s1:
    label: "Gaussian AR 12/2, seed 1"
    set: &gauss
      /particles/0/aspect_ratio: {form: gaussian, mean: 12.0, sd: 2.0, min: 2.0}
      /output/histogram_edges: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, 13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5, 20.5, 21.5]
  gauss-s2:
    label: "Gaussian AR 12/2, seed 2"
    set: {<<: *gauss, /seed: 2}
  gauss-s3:
    label: "Gaussian AR 12/2, seed 3"
    set: {<<: *gauss, /seed: 3}
  gauss-test1:
    label: "Gaussian, break test every step"
    set: {<<: *gauss, /breakage/test_every: 1}
  gauss-planeD:
    label: "Gaussian, planes every D (not R)"
    set: {<<: *gauss, /breakage/plane_spacing_radii: 2.0}
families:
  initial:
    title: "initial distribution, three seeds each"
    variants: [mono-s1, mono-s2, mono-s3, gauss-s1, gauss-s2, gauss-s3]
  test:
    title: "break-test interval and plane spacing (Gaussian, seed 1)"
    variants: [gauss-s1, gauss-test1, gauss-planeD]
