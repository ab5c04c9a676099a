# A sweep small enough for the tests and a first try (snakemake --cores 2: about half a minute):
# the tiny test scene at two impeller speeds. The format (see also sweep-paper.yaml):
#   base_scene: the scene every variant starts from (relative to the repository root)
#   out:        the sweep's folder (relative to where snakemake runs); each variant runs the
#               Makefile chain in out/<variant>/
#   variants:   name -> {label, set: {JSON pointer into the base scene: value}}; a pointer that
#               does not exist in the base scene is refused (workflows/scene-variant)
#   families:   name -> {title, variants: [...]}: one panel of the summary figure each
#   set_all:    {JSON pointer: value} applied to every variant before its own set (a seed, say:
#               add a second --configfile with out and set_all, as data/workflows/seed2.yaml)
#   optional:   band_members, band_seed, threads (of each DEM), build, python, dem_flags,
#               extract_flags, pbm_flags, report_flags, resources: {dem|small: {mem_mb, runtime}}
description: "Tiny scene (data/workflows/tiny-scene.json) at 45 and 60 rpm"
base_scene: data/workflows/tiny-scene.json
out: run/sweep-tiny
band_members: 50
band_seed: 1
threads: 2
dem_flags: "--no-frames"
variants:
  rpm45:
    label: "45 rpm (base)"
    set: {}
  rpm60:
    label: "60 rpm"
    set:
      /phases/2/walls/impeller/rotate/rpm: 60
families:
  speed:
    title: "impeller speed (cf. paper Fig. 17)"
    variants: [rpm45, rpm60]
