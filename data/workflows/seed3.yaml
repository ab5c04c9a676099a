# Seed 3 of a sweep: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-paper.yaml data/workflows/seed3.yaml
out: run/sweep-paper-s3
set_all: {/seed: 3}
