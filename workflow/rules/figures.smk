# Figure notebooks: read the merged cubes, write results/<scale>/figures and tables.
CASE_ALGOS = {env: CFG["cases"][env]["algos"] for env in ENVS}
ENSEMBLES = [a for a in ALGOS if hc.is_ensemble(CFG, a)]
# `snakemake --report report.html`: every figure and table is marked with report(), a caption
# from workflow/report/ (a caption's path is relative to this file), the paper item it reproduces
# as the category and the environment as the subcategory.
ENV_TITLES = {"ks": "Kuramoto-Sivashinsky", "gyre": "double gyre"}
BOTH = "both environments"
CAPTION = "../report/{}.rst"


def figure_parameters(**values):
    """Papermill parameters of a figure notebook: its inputs and settings, the output folders and
    the scale."""
    return parameters(**values, figures=FIG, tables=TAB, scale=CFG["scale"])


rule fig_training:
    input:
        notebook=ancient("notebooks/fig_training.ipynb"),
        training=CUBES["training"],
    output:
        [report(f"{FIG}/training_{env}.png", caption=CAPTION.format("training"),
                category="1. Training curves (Tables 1, 3)", subcategory=ENV_TITLES.get(env, env))
         for env in ENVS],
        [report(expand(f"{TAB}/training_{env}.{{ext}}", ext=["csv", "md"]),
                caption=CAPTION.format("training_table"), category="1. Training curves (Tables 1, 3)",
                subcategory=ENV_TITLES.get(env, env))
         for env in ENVS],
    log:
        notebook=figure_log("fig_training", "notebook"),
        text=figure_log("fig_training", "text"),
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
        [report(expand(f"{FIG}/robustness_{env}_{{scenario}}.png", scenario=SCENARIOS),
                caption=CAPTION.format("robustness"), category="2. Robustness (Figs. 3-5, 10-12)",
                subcategory=ENV_TITLES.get(env, env))
         for env in ENVS],
        [report(f"{FIG}/lambda_ablation_{env}.png", caption=CAPTION.format("lambda_ablation"),
                category="5. Lambda ablation (Appendix D)", subcategory=ENV_TITLES.get(env, env))
         for env in ENVS] if ENSEMBLES else [],
        report(f"{TAB}/robustness.csv", caption=CAPTION.format("robustness_table"),
               category="2. Robustness (Figs. 3-5, 10-12)", subcategory=BOTH),
        report(f"{TAB}/lambda_ablation.csv", caption=CAPTION.format("lambda_ablation_table"),
               category="5. Lambda ablation (Appendix D)", subcategory=BOTH) if ENSEMBLES else [],
    log:
        notebook=figure_log("fig_robustness", "notebook"),
        text=figure_log("fig_robustness", "text"),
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
        report(expand(f"{FIG}/ks_case_{{algo}}.png", algo=CASE_ALGOS["ks"]), caption=CAPTION.format("ks_case"),
               category="3. Fixed cases (Figs. 6-8, 13, Tables 2, 4)", subcategory=ENV_TITLES["ks"]),
        report(f"{FIG}/gyre_cases.png", caption=CAPTION.format("gyre_cases"),
               category="3. Fixed cases (Figs. 6-8, 13, Tables 2, 4)", subcategory=ENV_TITLES["gyre"]),
        [report(f"{FIG}/{env}_q.png", caption=CAPTION.format("q_map"), category="4. Ensemble Q (Figs. 9, 14)",
                subcategory=ENV_TITLES.get(env, env))
         for env in ENVS] if "hypember" in ALGOS else [],
        [report(expand(f"{TAB}/cases_{env}.{{ext}}", ext=["csv", "md"]), caption=CAPTION.format("cases_table"),
                category="3. Fixed cases (Figs. 6-8, 13, Tables 2, 4)", subcategory=ENV_TITLES.get(env, env))
         for env in ENVS],
    log:
        notebook=figure_log("fig_cases", "notebook"),
        text=figure_log("fig_cases", "text"),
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
        report([f"{TAB}/hyperparameters.md", f"{TAB}/hyperparameters.csv"], caption=CAPTION.format("hyperparameters"),
               category="6. Hyperparameters (Appendix C)", subcategory="all agents"),
    log:
        notebook=figure_log("hyperparameters", "notebook"),
        text=figure_log("hyperparameters", "text"),
    params:
        papermill=parameters(scale=CFG["scale"], tables=TAB,
                             config={k: CFG[k] for k in ("training", "agent_defaults", "algorithms")}),
        code=code_hash("notebooks/hyperparameters.ipynb"),
    threads: 1
    shell:
        PAPERMILL
