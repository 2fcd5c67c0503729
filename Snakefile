# hypember: regenerate every table and figure of the paper.
#   snakemake --cores 2                         the default (quick) scale
#   snakemake --cores 2 --config scale=smoke    the whole DAG in minutes
#   snakemake --profile workflow/profiles/slurm --config scale=paper
from pathlib import Path

from hypember import config as hc

configfile: "config.yaml"

# Validate the whole config and the chosen scale before any job is scheduled. The snakemake a
# job starts itself (twice per Slurm job: the jobstep, then its srun) gets the same config and
# skips the checks, which cost 2.4 s per start (jsonschema's and torch's imports, every env built).
CFG = hc.resolve(dict(config), schema_path=Path(workflow.basedir) / hc.SCHEMA,
                 validated=workflow.is_main_process)
if workflow.is_main_process:
    hc.check(CFG)
R = f"results/{CFG['scale']}"

include: "workflow/rules/common.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/cases.smk"
include: "workflow/rules/figures.smk"


rule all:
    input:
        rules.fig_training.output,
        rules.fig_robustness.output,
        rules.fig_cases.output,
        rules.hyperparameters.output,
