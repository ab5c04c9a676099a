# Seed 2 of data/workflows/sweep-sizes-full-gap.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-full-gap.yaml data/workflows/sizes-full-gap-seed2.yaml
out: run/sweep-sizes-full-gap-s2
set_all: {/seed: 2}
