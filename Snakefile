# hypember: regenerate every table and figure of the paper.
#   snakemake --cores 2                         the default (quick) scale
#   snakemake --cores 2 --config scale=smoke    the whole DAG in minutes
#   snakemake --profile workflow/profiles/slurm --config scale=paper
from pathlib import Path

from hypember import config as hc

configfile: "config.yaml"

# Validate the whole config and the chosen scale before any job is scheduled.
CFG = hc.resolve(dict(config), schema_path=Path(workflow.basedir) / hc.SCHEMA)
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
