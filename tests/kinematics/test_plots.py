"""Compatibility figures."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fdtool.kinematics import reconstruct  # noqa: E402
from fdtool.plotting.compat import plot_compat, plot_compat_residuals  # noqa: E402

from ._truth import make_flight  # noqa: E402


def test_plots_draw_every_output():
    fl, _ = make_flight(31, duration_s=6.0, rate_hz=25.0)
    res = reconstruct(fl, None)
    fig = plot_compat(res)
    assert len(fig.axes) == len(res.measured)
    line = fig.axes[1].lines[1]  # alpha, reconstructed, in degrees
    np.testing.assert_allclose(line.get_ydata(), np.degrees(res.reconstructed["alpha"]))
    plt.close(fig)
    fig, axs = plt.subplots(len(res.measured), 1)
    assert plot_compat_residuals(res, ax=axs) is fig
    assert "rms" in axs[0].texts[0].get_text()
    plt.close(fig)
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="axes"):
        plot_compat(res, ax=ax)
    plt.close(fig)
