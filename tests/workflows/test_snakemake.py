"""Snakemake dry runs of workflows/Snakefile: on the shipped sweep configs and with the SLURM profile
they list the expected jobs (nothing runs and nothing is submitted), and the profile's cluster
command is complete: a stand-in sbatch on PATH receives it for one job and runs the job script."""
import os
import re
import shutil
import stat
import sys
import tempfile
import unittest

import support

SNAKEMAKE = shutil.which("snakemake")
try:
    import yaml
except ImportError:
    yaml = None
if SNAKEMAKE is None or yaml is None:
    print("skipped: no snakemake (Debian package snakemake) or no PyYAML")
    sys.exit(support.SKIP)
SNAKEFILE = os.path.join(support.ROOT, "workflows", "Snakefile")
PROFILE = os.path.join(support.ROOT, "workflows", "profiles", "slurm")
CONFIGS = {name: os.path.join(support.ROOT, "data", "workflows", f"{name}.yaml") for name in ("sweep-tiny", "sweep-paper")}
PER_VARIANT = {"scene": 1, "dem": 1, "extract": 1, "histograms": 1, "pbm_runs": 1, "pbm": 2, "report": 1}


def job_counts(text):
    """The 'Job stats' table of a dry run: {rule: count}."""
    table = text.split("Job stats:", 1)[1]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s+\d+\s+\d+\s*$", table, re.M) if m.group(1) != "total"}


def expected(config):
    with open(config) as f:
        n = len(yaml.safe_load(f)["variants"])
    return {"all": 1, "summary": 1, **{rule: k * n for rule, k in PER_VARIANT.items()}}


class DryRuns(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="needle-snake-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def snakemake(self, config, *extra, env=None):
        out = os.path.join(self.tmp, "sweep")
        cmd = [SNAKEMAKE, "-s", SNAKEFILE, "--configfile", config, "--config", f"out={out}", "--nolock", *extra]
        return support.run(cmd, env=env, timeout=100)

    def test_shipped_configs_list_the_expected_jobs(self):
        for name, config in CONFIGS.items():
            r = self.snakemake(config, "-n", "-p", "--cores", "2")
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            self.assertEqual(job_counts(r.stdout), expected(config), name)
            self.assertIn("workflows/Makefile", r.stdout)

    def test_a_seed_config_sets_the_seed_of_every_variant_before_its_own_set(self):
        seed = os.path.join(support.ROOT, "data", "workflows", "seed2.yaml")
        out = os.path.join(self.tmp, "sweep")
        cmd = [SNAKEMAKE, "-s", SNAKEFILE, "--configfile", CONFIGS["sweep-paper"], seed, "--config", f"out={out}", "--nolock",
               "-n", "-p", "--cores", "2"]
        r = support.run(cmd, timeout=100)
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])
        variants = [line for line in r.stdout.splitlines() if "scene-variant" in line]
        self.assertEqual(len(variants), expected(CONFIGS["sweep-paper"])["scene"])
        for line in variants:
            self.assertIn("--set=/seed=2", line)
        self.assertTrue(any("--set=/seed=2 --set=/phases/2/walls/impeller/rotate/rpm=30" in v for v in variants))

    def test_the_slurm_profile_dry_run_lists_the_same_jobs_with_their_resources(self):
        for name, config in CONFIGS.items():
            r = self.snakemake(config, "-n", "--profile", PROFILE, "--cores", "16")
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            self.assertEqual(job_counts(r.stdout), expected(config), name)
            dem = r.stdout[r.stdout.index("rule dem:"):][:1500]
            self.assertRegex(dem, r"threads: 2")
            self.assertRegex(dem, r"mem_mb=\d+")
            self.assertRegex(dem, r"runtime=\d+")

    def test_the_profile_cluster_command_reaches_sbatch(self):
        bin_dir = os.path.join(self.tmp, "bin")
        os.makedirs(bin_dir)
        log = os.path.join(self.tmp, "sbatch.log")
        sbatch = os.path.join(bin_dir, "sbatch")
        with open(sbatch, "w") as f:  # records its arguments, runs the job script, prints a job id
            f.write(f'#!/bin/sh\necho "$@" >> {log}\nfor last; do :; done\nsh "$last" > /dev/null 2>&1\necho 4242\n')
        os.chmod(sbatch, os.stat(sbatch).st_mode | stat.S_IEXEC)
        # CI=true: snakemake polls a cluster job every second instead of every ten
        env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ["PATH"], CI="true")
        target = os.path.join(self.tmp, "sweep", "rpm45", "scene.json")
        r = self.snakemake(CONFIGS["sweep-tiny"], "--profile", PROFILE, "--jobs", "1", "--latency-wait", "5", target,
                           "--directory", self.tmp, env=env)
        self.assertEqual(r.returncode, 0, r.stdout[-2000:] + r.stderr[-3000:])
        with open(log) as f:
            args = f.read()
        for want in ("--job-name=needle-scene-variant=rpm45", "--cpus-per-task=1", "--mem=2000", "--time=10", "--output=logs/slurm/scene-"):
            self.assertIn(want, args)
        self.assertTrue(os.path.isfile(target))


if __name__ == "__main__":
    sys.exit(unittest.main())
