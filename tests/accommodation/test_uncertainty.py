"""Propagation of the parameter covariance: linearised against closed form, checked by sampling."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fdtool.accommodation import accommodate, propagate
from fdtool.errors import ConfigError

from .test_model import MODEL_FILE


def test_linear_function_closed_form_and_sampling() -> None:
    theta = np.array([1.0, -2.0, 0.5])
    cov = np.array([[0.04, 0.01, 0.0], [0.01, 0.09, -0.02], [0.0, -0.02, 0.01]])
    a = np.array([2.0, -1.0, 3.0])
    p = propagate(lambda t: {"y": float(a @ t), "z": float(t[0])}, theta, cov, n_samples=4000, seed=1)
    assert p.estimate("y")[0] == pytest.approx(a @ theta)
    assert p.estimate("y")[1] == pytest.approx(math.sqrt(a @ cov @ a), rel=1e-9)
    assert p.cov[0, 1] == pytest.approx(a @ cov[:, 0], rel=1e-9)
    # 4000 draws: the sample σ is within a few percent (its relative σ is 1/sqrt(2N) = 1.1 %)
    assert p.sample_std[0] == pytest.approx(p.estimate("y")[1], rel=0.05)
    assert p.nonlinear() == ()
    q = propagate(lambda t: {"y": float(a @ t), "z": float(t[0])}, theta, cov, n_samples=4000, seed=1)
    assert np.array_equal(p.sample_std, q.sample_std)  # same seed, same numbers


def test_nonlinear_output_is_flagged_and_failures_counted() -> None:
    def f(t: np.ndarray) -> dict[str, float]:
        if t[0] > 2.5:
            raise ConfigError("no answer here")
        return {"sq": float(t[0] ** 2)}

    p = propagate(f, np.array([0.1]), np.array([[1.0]]), n_samples=500, seed=0)
    assert p.estimate("sq")[1] == pytest.approx(0.2, rel=1e-6)  # |d(t^2)/dt| σ = 2 * 0.1 * 1
    assert p.sample_std[0] > 1.0 and p.nonlinear() == ("sq",)
    assert 0 < p.n_failed < 20  # P(t > 2.5) = 0.8 %


def test_exact_model_has_zero_sigma_and_no_sampling() -> None:
    p = propagate(lambda t: {"y": 3.0}, np.zeros(0), np.zeros((0, 0)), n_samples=100)
    assert p.estimate("y")[1] == 0.0 and p.n_samples == 0 and p.sample_std is None


def test_mixer_sigma_from_model_file_matches_closed_form(tmp_path: Path) -> None:
    """u2 = -(b2 . b1) u1 / |b2|^2: its derivatives in b2 give the σ of the stabilizer command."""
    f = tmp_path / "m.toml"
    f.write_text(MODEL_FILE)
    r = accommodate(f, "da:stuck=0.1rad", slow="dstab", method="mixer", samples=2000, seed=4)
    b1 = np.array([0.0, 0.210, 0.0199, 0.0])
    b2 = np.array([0.0, 0.279, 0.0179, 0.0])
    n2 = b2 @ b2
    grad = -0.1 * (b1 * n2 - 2 * (b2 @ b1) * b2) / n2**2  # d u2 / d b2
    sig = math.sqrt(grad[1] ** 2 * 0.01**2 + grad[2] ** 2 * 0.001**2)
    q = r.methods["mixer"].command("dstab")
    assert q.value == pytest.approx(-0.1 * (b2 @ b1) / n2, rel=1e-12)
    assert q.stderr == pytest.approx(sig, rel=1e-5)
    assert q.sample_std == pytest.approx(sig, rel=0.1)
