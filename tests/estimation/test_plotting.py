"""Estimation figures: measured vs modelled, residuals, estimates with intervals."""

from __future__ import annotations

import warnings

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from fdtool.estimation import estimate  # noqa: E402
from fdtool.plotting.estimation import plot_estimates, plot_fit, plot_residuals  # noqa: E402
from fdtool.settings import EstimationSettings  # noqa: E402

from .helpers import simulate  # noqa: E402


@pytest.fixture(scope="module")
def results():
    fl, ac, _ = simulate(31, duration=12.0, axes="longitudinal", coloured_noise=0.003)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return estimate(fl, ac, [(0.0, 6.0), (6.5, 12.0)], EstimationSettings(models=("Cm",)))


def test_plots(results) -> None:
    ee, fd = results
    for r in (ee, fd):
        fig = plot_fit(r)
        ax = fig.axes[0]
        assert ax.get_legend() is not None and len(ax.lines) >= 2
        plt.close(fig)
        fig = plot_residuals(r)
        assert fig.axes[0].lines
        plt.close(fig)
    # two segments: each drawn separately (measured and model), the join marked, residuals below
    fig = plot_fit(ee)
    data = [ln for ln in fig.axes[0].lines if len(ln.get_xdata()) > 2]
    assert len(data) == 4
    assert len(fig.axes) == 2 and len(fig.axes[1].lines) >= 2
    plt.close(fig)
    # a cap on the segments shown: the title says so
    fig = plot_fit(ee, max_segments=1)
    assert len([ln for ln in fig.axes[0].lines if len(ln.get_xdata()) > 2]) == 2
    assert "worst-fitted of 2" in fig.axes[0].get_title()
    plt.close(fig)
    fig = plot_estimates([ee, fd])
    titles = [a.get_title() for a in fig.axes if a.get_visible()]
    assert titles == ["Cm_alpha", "Cm_q", "Cm_de"]
    plt.close(fig)


def test_plot_on_given_axes(results) -> None:
    fig, ax = plt.subplots()
    assert plot_fit(results[0], ax=ax) is fig
    plt.close(fig)


def test_worst_segments_are_the_largest_residuals_in_time_order() -> None:
    import numpy as np

    from fdtool.plotting.estimation import worst_segments

    res = np.concatenate([np.full(10, 1.0), np.full(10, 5.0), np.full(10, 0.1), np.full(10, 3.0)])
    sl = [slice(i * 10, i * 10 + 10) for i in range(4)]
    assert worst_segments(res, sl, 2) == [1, 3]
    assert worst_segments(res, sl, 9) == [0, 1, 2, 3]
    assert worst_segments(np.zeros(40), sl, 2) == [0, 1]  # ties: the earlier ones


def test_estimates_figure_leaves_out_per_maneuver_biases_and_draws_truth(results) -> None:
    ee, fd = results
    assert any(n.startswith("Cm_0") for n in ee.table.names)
    fig = plot_estimates([ee, fd], truth={"Cm_q": -4.0})
    titles = [a.get_title() for a in fig.axes if a.get_visible()]
    assert not any(t.startswith("Cm_0") for t in titles)
    q = [a for a in fig.axes if a.get_title() == "Cm_q"][0]
    assert any(np.allclose(ln.get_ydata(), -4.0) for ln in q.lines)
    plt.close(fig)
