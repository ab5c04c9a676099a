# Seed 2 of a sweep: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-paper.yaml data/workflows/seed2.yaml
out: run/sweep-paper-s2
set_all: {/seed: 2}
