"""Estimation figures: measured vs modelled, residuals, estimates with intervals."""

from __future__ import annotations

import warnings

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
    # two segments: each drawn separately
    fig = plot_fit(ee)
    assert len(fig.axes[0].lines) == 4
    plt.close(fig)
    fig = plot_estimates([ee, fd])
    titles = [a.get_title() for a in fig.axes if a.get_visible()]
    assert titles == ["Cm_alpha", "Cm_q", "Cm_de"]
    plt.close(fig)


def test_plot_on_given_axes(results) -> None:
    fig, ax = plt.subplots()
    assert plot_fit(results[0], ax=ax) is fig
    plt.close(fig)
