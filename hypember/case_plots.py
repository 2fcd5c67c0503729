"""Each environment's fixed-case figures (Figs. 6-8, 13). An environment's spec names its function
(`case_plot`, 'module:function') and the file names it saves (`case_figures`);
`hypember.figures.plot_cases` calls it, so the physics modules draw nothing.

A function takes the case cube `ds` (dims algo, condition, step, ...), the case's reset options
`case`, the evaluation env kwargs and `save(fig, name)`, which writes one figure.
"""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hypember.envs.gyre import velocity
from hypember.figures import REFERENCE_STYLES, agents, label


def ks_cases(ds, case, env_kwargs, save):
    """Per agent (the references' fields are not figures): the field, the sensors, the actions
    and |y| over the RL steps, one column per condition (Figs. 6-8)."""
    for algo in agents(ds):
        c_all = ds.sel(algo=algo)
        conditions = c_all["condition"].values
        fig, axes = plt.subplots(4, len(conditions), figsize=(3.2 * len(conditions), 8),
                                 squeeze=False, sharex=True, sharey="row")
        for j, condition in enumerate(conditions):
            c = c_all.sel(condition=condition).dropna("step", how="all")
            t = c["step"].values
            field = axes[0, j].pcolormesh(t, c["x"], c["y"].T, cmap="RdBu_r", vmin=-3, vmax=3,
                                          shading="auto")
            axes[1, j].plot(t, c["obs"].isel(obs_dim=slice(0, -1)))  # the sensors: all but mu
            axes[2, j].plot(t, c["action"])
            error = axes[3, j].pcolormesh(t, c["x"], abs(c["y"]).T, cmap="magma", vmin=0, vmax=3,
                                          shading="auto")
            axes[0, j].set_title(condition)
        for i, name in enumerate(["x", "sensors", "actions", "x"]):
            axes[i, 0].set_ylabel(name)
        # one colour scale per field row (the same limits in every column), beside the last;
        # its arrows: values beyond the limits are drawn at them
        for row, mesh, name, extend in ((0, field, "y(x, t)", "both"),
                                        (3, error, "|error| = |y(x, t)|", "max")):
            fig.colorbar(mesh, cax=axes[row, -1].inset_axes([1.04, 0.0, 0.04, 1.0]), label=name,
                         extend=extend)
        axes[-1, 0].set_xlabel("RL step")
        fig.suptitle(f"{label(algo)} on the KS case")
        save(fig, f"ks_case_{algo}")


def gyre_cases(ds, case, env_kwargs, save):
    """Every agent's path and the classical one (dashed) over the flow at t = 0, one panel per
    condition (Fig. 13); zero action is left out (its path is the flow's drift alone)."""
    conditions = ds["condition"].values
    paths = agents(ds) + [r for r in ("classical",) if r in ds["algo"].values]
    X, Y = np.meshgrid(np.linspace(0, 2, 21), np.linspace(0, 1, 11))
    U, V = velocity(X, Y, 0.0, *case["mu"], A=env_kwargs["A"])
    fig, axes = plt.subplots(1, len(conditions), figsize=(4 * len(conditions), 2.6), squeeze=False)
    for ax, condition in zip(axes[0], conditions):
        ax.quiver(X, Y, U, V, color="0.75", scale=8)
        ax.plot(*case["start"], "b*", ms=10)
        ax.plot(*case["target"], "r*", ms=10)
        for algo in paths:
            c = ds.sel(algo=algo, condition=condition).dropna("step", how="all")
            ax.plot(c["state"].sel(component="x"), c["state"].sel(component="y"), label=label(algo),
                    **REFERENCE_STYLES.get(algo, {}))
        ax.set(xlim=(0, 2), ylim=(0, 1), title=condition, aspect="equal")
    fig.legend(*axes[0][0].get_legend_handles_labels(), loc="upper center",
               bbox_to_anchor=(0.5, 0.02), ncol=len(paths), fontsize=7, frameon=False)
    save(fig, "gyre_cases")
