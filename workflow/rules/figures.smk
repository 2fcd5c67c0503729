# Figure notebooks: read the merged cubes, write results/<scale>/figures and tables.
CASE_ALGOS = {env: CFG["cases"][env]["algos"] for env in CASE_ENVS}
ENSEMBLES = [a for a in ALGOS if hc.is_ensemble(CFG, a)]
# `snakemake --report report.html`: every figure and table is marked with report(), a caption
# from workflow/report/ (a caption's path is relative to this file), the paper item it reproduces
# as the category and the environment as the subcategory.
ENV_TITLES = {env: vec_class(env).label or env for env in ENVS}
BOTH = "all environments"
CAPTION = "../report/{}.rst"
CASES = "3. Fixed cases (Figs. 6-8, 13, Tables 2, 4)"


def case_caption(env):
    """An environment's own caption of its fixed-case figures, else the generic one."""
    own = Path(workflow.basedir) / "workflow" / "report" / f"{env}_cases.rst"
    return CAPTION.format(f"{env}_cases" if own.exists() else "cases")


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
                                    window=CFG["report"]["training_curve_window"],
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
        cases=[CUBES[f"cases_{env}"] for env in CASE_ENVS],
    output:
        [report(expand(f"{FIG}/{{name}}.png", name=vec_class(env).case_figures(CASE_ALGOS[env])),
                caption=case_caption(env), category=CASES, subcategory=ENV_TITLES[env])
         for env in CASE_ENVS if vec_class(env).case_figures(CASE_ALGOS[env])],
        [report(f"{FIG}/{env}_q.png", caption=CAPTION.format("q_map"), category="4. Ensemble Q (Figs. 9, 14)",
                subcategory=ENV_TITLES[env])
         for env in CASE_ENVS if "hypember" in CASE_ALGOS[env]],
        [report(expand(f"{TAB}/cases_{env}.{{ext}}", ext=["csv", "md"]), caption=CAPTION.format("cases_table"),
                category=CASES, subcategory=ENV_TITLES[env])
         for env in CASE_ENVS],
    log:
        notebook=figure_log("fig_cases", "notebook"),
        text=figure_log("fig_cases", "text"),
    params:
        papermill=figure_parameters(
            cases={env: CUBES[f"cases_{env}"] for env in CASE_ENVS},
            env_classes={env: CFG["envs"][env]["class"] for env in CASE_ENVS},
            resets={env: {k: v for k, v in CFG["cases"][env]["reset"].items() if k != "seed"} for env in CASE_ENVS},
            env_kwargs={env: hc.eval_env_kwargs(CFG, env) for env in CASE_ENVS}),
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
                             config={**{k: CFG[k] for k in ("training", "agent_defaults", "algorithms")},
                                     **hc.plugins(CFG)}),
        code=code_hash("notebooks/hyperparameters.ipynb"),
    threads: 1
    shell:
        PAPERMILL


# the paper's claims compare its five agents on its two systems: a run of fewer tests none
CLAIMS_RUN = set(hc.registry.PAPER) <= set(ALGOS) and {"ks", "gyre"} <= set(ENVS)


rule fig_claims:
    # every paired comparison the report's verdicts rest on, from the merged cubes (hypember.claims)
    input:
        CUBES.values(),
    output:
        report(f"{FIG}/claims.png", caption=CAPTION.format("claims"), category="0. The paper's claims",
               subcategory=BOTH),
    params:
        scale=CFG["scale"],
    threads: 1
    run:
        from hypember.claims import figure

        figure.save_run(Path(CUBES["training"]).parent, params.scale, output[0])


rule reproduction:
    # REPRODUCTION.md, README's headline and docs/studies.md's width answer, rewritten from the
    # committed evidence's cubes (asked for by name, never by `rule all`: `snakemake --cores 1
    # reproduction`); the marker under results/ is the rule's output, so that a failed run never
    # deletes the tracked page
    input:
        sorted(Path(workflow.basedir).glob(f"{layout.EVIDENCE}/*/cubes/*.nc")),
        "hypember/claims/paper.yaml",
    output:
        touch("results/reproduction.written"),
    threads: 1
    shell:
        "python workflow/scripts/reproduction.py --write"
