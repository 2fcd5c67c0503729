"""hypember.figures: reference controllers beside the agents, and an axis a failed agent does not set."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from hypember import figures  # noqa: E402


def test_references_are_split_from_the_agents_and_come_last():
    agents, refs = figures.split_references(["classical", "hypember", "zero", "td3", "mine"])
    assert (agents, refs) == (["td3", "hypember", "mine"], ["zero", "classical"])
    ds = xr.Dataset(coords={"algo": ["zero", "hypember", "classical", "td3"]})
    assert figures.algos(ds) == ["td3", "hypember", "zero", "classical"]
    assert (figures.label("zero"), figures.label("classical")) == ("zero action", "classical")
    assert figures.shown_selections("zero", {"hypember": "ua_0.25"}) == ["mean"]
    assert figures.curve_name("hypember", "ua_0.25") == "HypEMBER-UA"


def test_a_references_seed_copies_are_one_evaluation_but_an_agents_seeds_are_kept():
    one = np.array([[1.0, 2.0, np.nan]])
    copies = xr.DataArray(np.repeat(one, 3, axis=0), dims=("seed", "episode"))
    assert figures.one_evaluation(copies).sizes["seed"] == 1
    trained = copies.copy(data=copies.values + np.arange(3)[:, None])
    assert figures.one_evaluation(trained).sizes["seed"] == 3


def test_summary_along_a_dimension_has_the_table_columns():
    da = xr.DataArray(np.arange(12.0).reshape(2, 3, 2), dims=("level", "seed", "episode"),
                      coords={"level": [0.0, 0.2]})
    table = figures.summary_along(da, "level")
    assert list(table.index) == [0.0, 0.2]
    assert table.loc[0.0, "mean"] == pytest.approx(2.5) and table.loc[0.2, "median"] == pytest.approx(8.5)
    assert {"ci_low", "ci_high", "iqm", "std", "seeds"} <= set(table.columns)


def curves(failed=-110_000.0):
    x = np.arange(4.0)
    agents = [figures.Curve(name, x, base + x, base + x - 5, base + x + 5)
              for name, base in (("a", -100.0), ("b", -120.0), ("c", -150.0), ("d", -110.0))]
    broken = figures.Curve("broken", x, np.full(4, failed), np.full(4, 2 * failed), np.full(4, 0.0))
    zero = figures.Curve("zero action", None, np.array([-300.0]), reference="zero")
    return agents + [broken, zero]


def test_a_failed_agent_is_off_scale_and_the_references_are_on_it():
    low, high, off = figures.axis_limits(curves())
    assert off == ["broken"]
    assert low < -300 and -97 < high < 0  # the reference sets the bottom, not the failed agent; every
    # point of the other agents' level curves is on the axis
    fig, ax = plt.subplots()
    assert figures.draw(ax, curves()) == ["broken"]
    assert ax.get_ylim() == pytest.approx((low, high))
    labels = ax.get_legend_handles_labels()[1]
    assert "broken (off scale, median -110k)" in labels and "zero action" in labels
    plt.close(fig)


def test_without_a_failure_nothing_is_off_scale():
    low, high, off = figures.axis_limits(curves(failed=-160.0))
    assert off == [] and low < -300 and high > -97


def test_an_early_spike_of_an_episode_curve_is_cut_at_the_axis():
    rng = np.random.default_rng(0)
    episodes = [figures.Curve(n, np.arange(200.0), -100 + 10 * rng.standard_normal(200)) for n in "abc"]
    episodes[0].mean[5] = -2000.0  # one bad exploration episode
    low, high, off = figures.axis_limits(episodes)
    assert off == [] and -2000 < low < min(np.delete(episodes[0].mean, 5).min(), episodes[1].mean.min())


def test_one_catastrophic_evaluation_point_does_not_set_the_scale():
    x = np.arange(6.0)
    curves = [figures.Curve(n, x, np.array([-300.0, -150, -120, -110, -100, -95]) + i) for i, n in enumerate("abcde")]
    curves[0].mean[0] = -13000.0  # an early policy that flew off the domain
    curves.append(figures.Curve("zero", None, np.array([-466.0]), reference="zero"))
    low, high, off = figures.axis_limits(curves)
    assert off == [] and -13000 < low < -466  # cut and marked; the reference stays on the axis


def test_a_reference_far_beyond_every_agent_is_off_scale_and_labelled_with_its_value():
    x = np.arange(8.0)
    curves = [figures.Curve(n, x, np.array([-1300.0, -400, -150, -120, -110, -100, -95, -90]) - 10 * i)
              for i, n in enumerate("abcde")]  # learning curves: their early points are cut
    curves += [figures.Curve("zero action", None, np.array([-2300.0]), reference="zero"),
               figures.Curve("classical", None, np.array([-92.0]), reference="classical")]
    assert figures.axis_limits(curves)[0] < figures.axis_limits(curves, tail=0.5)[0] - 100  # the early points
    # set the span over the whole curves, and only there
    low, high, off = figures.axis_limits(curves, tail=0.5)
    assert off == ["zero action"]
    assert -1300 < low and (high - low) < 5 * (150 - 90)  # the final differences are readable
    assert low < -92 < high  # the classical reference near the agents still sets the scale
    fig, ax = plt.subplots()
    assert figures.draw(ax, curves, tail=0.5) == ["zero action"]
    assert "zero action (off scale, -2.3k)" in ax.get_legend_handles_labels()[1]
    plt.close(fig)
    # an agent as bad as the far reference is off scale too: the far reference anchors nothing
    failed = curves[:5] + [figures.Curve("f", x, np.full(8, -2200.0))] + curves[5:]
    assert figures.axis_limits(failed, tail=0.5)[2] == ["f", "zero action"]


def test_a_reference_that_would_squash_the_agents_into_a_quarter_of_the_axis_is_off_scale():
    """KS at long: the agents from -80 (0 %) to -850 (40 %), classical among them, zero action at
    -2,280: on the axis it would leave the agents' 0-10 % differences a few pixels high."""
    levels = np.array([0.0, 0.05, 0.1, 0.2, 0.3, 0.4])
    curves = [figures.Curve(n, levels, np.array(ys, float)) for n, ys in (
        ("a", [-85, -90, -110, -200, -450, -740]), ("b", [-110, -120, -130, -210, -300, -550]),
        ("c", [-145, -150, -160, -230, -380, -620]))]
    curves += [figures.Curve("classical", levels, np.array([-72.0, -80, -120, -270, -580, -850]),
                             reference="classical"),
               figures.Curve("zero action", None, np.array([-2280.0]), reference="zero")]
    low, high, off = figures.axis_limits(curves)
    assert off == ["zero action"]
    assert -1100 < low < -864 and high > -72  # every agent and the classical curve stay on the axis


def test_an_agent_keeps_its_colour_whichever_agents_a_figure_draws():
    everyone = figures.palette(["TD3", "HypeRL", "PolyL0-TD3", "SUNRISE", "HypEMBER", "HypEMBER-UA"])
    three = figures.palette(["HypeRL", "SUNRISE", "HypEMBER", "HypEMBER-UA"])
    assert all(three[n] == everyone[n] for n in three)
    assert len(set(everyone.values())) == 6
    mine = figures.palette(["HypeRL", "my agent"])  # an unregistered agent takes a colour no agent has
    assert mine["my agent"] not in everyone.values() and mine["HypeRL"] == everyone["HypeRL"]
    assert list(figures.palette(["mean", "ua_0.25"]).values()) == list(figures.palette(["x", "y"]).values())


def test_the_environments_import_no_plotting_code():
    """Physics modules hold no drawing: no import of matplotlib, seaborn or hypember's plotting
    modules anywhere under hypember/envs/, at module level or inside a function."""
    import ast
    from pathlib import Path

    plotting = ("matplotlib", "seaborn", "hypember.figures", "hypember.case_plots")
    for path in (Path(figures.__file__).parent / "envs").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not [n for n in names if n.startswith(plotting)], f"{path.name}:{node.lineno}"


def test_plot_cases_draws_what_the_spec_names():
    from hypember.envs import vec_class

    class Silent:
        case_plot = ""

    figures.plot_cases(Silent, None, {}, {}, save=None)  # draws nothing, saves nothing
    drawn = []

    class Named:
        case_plot = f"{__name__}:_record_case_plot"

    figures.plot_cases(Named, "cube", {"mu": 1}, {}, lambda fig, name: drawn.append(name))
    assert drawn == ["recorded"]
    assert {vec_class(e).case_plot for e in ("ks", "gyre")} == {
        "hypember.case_plots:ks_cases", "hypember.case_plots:gyre_cases"}


def _record_case_plot(ds, case, env_kwargs, save):
    assert (ds, case) == ("cube", {"mu": 1})
    save(None, "recorded")
