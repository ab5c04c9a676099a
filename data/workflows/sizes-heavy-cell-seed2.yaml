# Seed 2 of data/workflows/sweep-sizes-heavy-cell.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-heavy-cell.yaml data/workflows/sizes-heavy-cell-seed2.yaml
out: run/sweep-sizes-heavy-cell-s2
set_all: {/seed: 2}
