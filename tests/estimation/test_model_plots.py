"""Figures of the model-based methods: every function returns a Figure for each kind of result."""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from fdtool.dsp.freqresp import frequency_response  # noqa: E402
from fdtool.dynamics import build_model  # noqa: E402
from fdtool.estimation.output_error import Maneuver, fit_output_error  # noqa: E402
from fdtool.estimation.transfer import FrequencyFitSettings, fit_frequency_output_error  # noqa: E402
from fdtool.estimation.verify import predict_maneuver  # noqa: E402
from fdtool.plotting.freqresp import (model_fit_figures, plot_bode, plot_convergence, plot_model_fit,  # noqa: E402
                                      plot_prediction, plot_whiteness)

from .test_output_error import sp_maneuvers  # noqa: E402
from .test_transfer import LOES, TRUE, sweep  # noqa: E402


def test_output_error_figures():
    m, mans = sp_maneuvers(n_man=3, trims=((0.05, 0.0), (0.08, 0.0), (0.06, 0.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_output_error(m, mans[:2])
    figs = model_fit_figures(res)
    assert [s for s, _ in figs] == ["fit", "whiteness", "convergence"]
    assert all(isinstance(f, Figure) for _, f in figs) and len(figs[0][1].axes) == 2
    fig = plot_prediction(predict_maneuver(res, mans[2]))
    assert len(fig.axes) == 2 and "U =" in fig.axes[0].texts[0].get_text()
    _, axs = plt.subplots(2, 1)
    assert plot_model_fit(res, ax=axs) is axs[0].figure
    for f in [f for _, f in figs] + [fig]:
        plt.close(f)
    plt.close("all")


def test_frequency_domain_figures():
    m = build_model("loes", LOES)
    t, u = sweep(T=40.0)
    y = m.simulate(TRUE, u, 0.02) + 0.01 * np.random.default_rng(0).normal(size=t.size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_frequency_output_error(m, [Maneuver(t, u[:, None], y[:, None])],
                                         FrequencyFitSettings(frequencies_hz=tuple(np.arange(0.05, 1.2, 0.05))))
    figs = dict(model_fit_figures(res))
    assert set(figs) == {"fit", "convergence"} and len(figs["fit"].axes) == 3
    fr = frequency_response(u, y, 0.02, input_names=("de",), output_names=("q",))
    fig = plot_bode(fr, "q", "de")
    assert [a.get_ylabel() for a in fig.axes] == ["magnitude (dB)", "phase (deg)", "γ²"]
    assert isinstance(plot_whiteness(res), Figure) and isinstance(plot_convergence(res), Figure)
    plt.close("all")
