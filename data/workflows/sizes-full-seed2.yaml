# Seed 2 of data/workflows/sweep-sizes-full.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-full.yaml data/workflows/sizes-full-seed2.yaml
out: run/sweep-sizes-full-s2
set_all: {/seed: 2}
