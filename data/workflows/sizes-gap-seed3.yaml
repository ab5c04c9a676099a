# Seed 3 of data/workflows/sweep-sizes-gap.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-gap.yaml data/workflows/sizes-gap-seed3.yaml
out: run/sweep-sizes-gap-s3
set_all: {/seed: 3}
