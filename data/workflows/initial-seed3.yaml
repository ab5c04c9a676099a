# Seed 3 of data/workflows/sweep-initial.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-initial.yaml data/workflows/initial-seed3.yaml
out: run/sweep-initial-s3
set_all: {/seed: 3}
