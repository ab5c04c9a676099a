# Seed 3 of data/workflows/sweep-sizes-heavy-cell.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-heavy-cell.yaml data/workflows/sizes-heavy-cell-seed3.yaml
out: run/sweep-sizes-heavy-cell-s3
set_all: {/seed: 3}
