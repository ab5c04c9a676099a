# Seed 2 of data/workflows/sweep-initial.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-initial.yaml data/workflows/initial-seed2.yaml
out: run/sweep-initial-s2
set_all: {/seed: 2}
