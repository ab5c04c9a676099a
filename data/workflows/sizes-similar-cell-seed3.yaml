# Seed 3 of data/workflows/sweep-sizes-similar-cell.yaml: a second --configfile after the sweep's own, e.g.
#   snakemake -s workflows/Snakefile --cores 2 --configfile data/workflows/sweep-sizes-similar-cell.yaml data/workflows/sizes-similar-cell-seed3.yaml
out: run/sweep-sizes-similar-cell-s3
set_all: {/seed: 3}
