# Figure notebooks: read the merged cubes, write results/<scale>/figures and tables.
FIG = f"{R}/figures"
TAB = f"{R}/tables"
CASE_ALGOS = {env: CFG["cases"][env]["algos"] for env in ENVS}
ENSEMBLES = [a for a in ALGOS if CFG["algorithms"][a]["family"] == "sunrise"]


def figure_parameters(**values):
    """Papermill parameters of a figure notebook: its inputs and settings, the output folders and
    the scale."""
    return parameters(**values, figures=FIG, tables=TAB, scale=CFG["scale"])


rule fig_training:
    input:
        notebook=ancient("notebooks/fig_training.ipynb"),
        training=CUBES["training"],
    output:
        expand(f"{FIG}/training_{{env}}.png", env=ENVS),
        expand(f"{TAB}/training_{{env}}.{{ext}}", env=ENVS, ext=["csv", "md"]),
    log:
        notebook=f"{R}/notebooks/fig_training.ipynb",
        text=f"{R}/logs/figures/fig_training.log",
    params:
        papermill=figure_parameters(training=CUBES["training"],
                                    last_fraction=CFG["report"]["training_reward_last"],
                                    shown={a: hc.headline_selection(CFG, a) for a in ALGOS}),
        code=code_hash("notebooks/fig_training.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule fig_robustness:
    input:
        notebook=ancient("notebooks/fig_robustness.ipynb"),
        robustness=CUBES["robustness"],
    output:
        expand(f"{FIG}/robustness_{{env}}_{{scenario}}.png", env=ENVS, scenario=SCENARIOS),
        expand(f"{FIG}/lambda_ablation_{{env}}.png", env=ENVS) if ENSEMBLES else [],
        f"{TAB}/robustness.csv",
        f"{TAB}/lambda_ablation.csv" if ENSEMBLES else [],
    log:
        notebook=f"{R}/notebooks/fig_robustness.ipynb",
        text=f"{R}/logs/figures/fig_robustness.log",
    params:
        papermill=figure_parameters(robustness=CUBES["robustness"],
                                    shown={a: hc.headline_selection(CFG, a) for a in ALGOS}),
        code=code_hash("notebooks/fig_robustness.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule fig_cases:
    input:
        notebook=ancient("notebooks/fig_cases.ipynb"),
        cases_ks=CUBES["cases_ks"],
        cases_gyre=CUBES["cases_gyre"],
    output:
        expand(f"{FIG}/ks_case_{{algo}}.png", algo=CASE_ALGOS["ks"]),
        f"{FIG}/gyre_cases.png",
        expand(f"{FIG}/{{env}}_q.png", env=ENVS) if "hypember" in ALGOS else [],
        expand(f"{TAB}/cases_{{env}}.{{ext}}", env=ENVS, ext=["csv", "md"]),
    log:
        notebook=f"{R}/notebooks/fig_cases.ipynb",
        text=f"{R}/logs/figures/fig_cases.log",
    params:
        papermill=figure_parameters(cases_ks=CUBES["cases_ks"], cases_gyre=CUBES["cases_gyre"],
                                    gyre_case={k: v for k, v in CFG["cases"]["gyre"]["reset"].items() if k != "seed"},
                                    gyre_A=CFG["envs"]["gyre"]["kwargs"]["A"]),
        code=code_hash("notebooks/fig_cases.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule hyperparameters:
    input:
        notebook=ancient("notebooks/hyperparameters.ipynb"),
        training=CUBES["training"],  # not read: the table is redone with the results it describes
    output:
        f"{TAB}/hyperparameters.md",
        f"{TAB}/hyperparameters.csv",
    log:
        notebook=f"{R}/notebooks/hyperparameters.ipynb",
        text=f"{R}/logs/figures/hyperparameters.log",
    params:
        papermill=parameters(scale=CFG["scale"], tables=TAB,
                             config={k: CFG[k] for k in ("training", "agent_defaults", "algorithms")}),
        code=code_hash("notebooks/hyperparameters.ipynb"),
    threads: 1
    shell:
        PAPERMILL
