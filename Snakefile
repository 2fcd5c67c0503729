# hypember: regenerate every table and figure of the paper.
#   snakemake --cores 2                         the default (quick) scale
#   snakemake --cores 2 --config scale=smoke    the whole DAG in minutes
#   snakemake --profile workflow/profiles/slurm --config scale=paper
import os
import sys
from pathlib import Path

from hypember import config as hc
from hypember import layout

configfile: "config.yaml"
report: "workflow/report/workflow.rst"  # snakemake --report report.html

# Validate the whole config and the chosen scale before any job is scheduled. The snakemakes a
# job starts itself (a run: rule; on a cluster the job step and its task) skip the checks, which
# cost 2.4 s per start (jsonschema's and torch's imports, every env built), when their config is
# the one the main snakemake checked: its digest travels in the job's environment.
CHECKED, DIGEST = "HYPEMBER_CHECKED_CONFIG", hc.digest(config)
checked = os.environ.get(CHECKED) == DIGEST
CFG = hc.resolve(dict(config), check_schema=not checked)
if not checked:
    for problem in hc.other_scale_problems(dict(config), CFG["scale"]):
        print(f"WARNING (a scale this run does not use): {problem}", file=sys.stderr)
    from hypember import jobs

    jobs.preflight(CFG)  # builds every env, agent and reference controller once
    os.environ[CHECKED] = DIGEST
R, EVIDENCE = layout.run_dir(CFG["scale"]), layout.evidence_dir(CFG["scale"])
if not checked and not Path(R).exists() and (Path(EVIDENCE) / "train").is_dir():
    print(f"NOTE: {EVIDENCE} holds the committed {CFG['scale']} run's jobs; to go on from "
          f"them rather than rerun them: python -m hypember.evidence resume {CFG['scale']}", file=sys.stderr)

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
        rules.fig_claims.output if CLAIMS_RUN else [],
