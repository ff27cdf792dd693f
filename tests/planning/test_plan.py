"""plan() end to end on a simulated flight: predictions, the default doublets, files, bad settings."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from fdtool.errors import ConfigError, OutputExistsError, ReaderError
from fdtool.planning import PlanSettings, plan, write_plan

from .flights import aircraft, fly_today

TARGETS = ("Cn_r", "CY_beta")
#: design-only prediction (no rehearsal) with two record lengths: the kernel's own numbers, fast
FAST = PlanSettings(realizations=0, record_lengths_s=(10.0, 20.0))


@pytest.fixture(scope="module")
def today(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fly_today(tmp_path_factory.mktemp("today"))


@pytest.fixture(scope="module")
def fast_plan(today):  # noqa: ANN001, ANN201
    return plan(today, aircraft(), targets=",".join(TARGETS), sigma_goal="5%", max_duration_s=30.0, settings=FAST)


def test_plan_predicts_less_than_today_and_beats_the_default_doublets(today, fast_plan) -> None:  # noqa: ANN001
    p = fast_plan
    assert p.targets == TARGETS and p.criterion == "D"
    assert 0 < p.duration_s <= 30.0 + 1e-9 and p.repeats >= 1
    # the reference is the default doublet set repeated to at least the plan's length (one unit more at most)
    assert p.reference.reference and p.reference.kind == "doublet"
    assert p.duration_s - 1e-9 <= p.reference.duration_s < p.duration_s + p.reference.unit_duration_s
    by_model = {r.model: r for r in today.results}
    for pr in p.predictions:
        # information only adds: nothing gets worse, and today's σ is the flight's own
        assert pr.planned <= pr.today * (1 + 1e-9)
        assert pr.today == pytest.approx(by_model[pr.model].table.se(pr.name), rel=1e-9)
    for t in TARGETS:
        pr = p.prediction(t)
        assert pr.target and pr.planned < 0.8 * pr.today
        assert pr.goal == pytest.approx(0.05 * abs(pr.value))
    # D-optimal: the targets' joint confidence volume beats the doublets at least as long (one target alone
    # need not: on this flight CY_beta's planned σ is 1.1 % above the doublets')
    assert p.best.criterion < p.reference.criterion
    assert p.prediction("Cn_r").planned < p.prediction("Cn_r").reference
    assert [c.criterion for c in p.candidates] == sorted(c.criterion for c in p.candidates)
    assert "not rehearsed" in " ".join(p.warnings)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.repeats = 3  # type: ignore[misc]


def test_goal_repeats_agree_with_the_predictions(fast_plan) -> None:  # noqa: ANN001
    """The goal's repeats and the planned σ come from the same information: 0 repeats is today, ``repeats`` the plan."""
    p = fast_plan
    n = p.goal_repeats
    today_ok = all(p.prediction(t).today <= p.goals[t] for t in TARGETS)
    planned_ok = all(p.prediction(t).planned <= p.goals[t] for t in TARGETS)
    assert n is not None
    assert (n == 0) == today_ok
    assert (n <= p.repeats) == planned_ok
    assert p.goal_time_s == pytest.approx(n * p.maneuver.duration_s)


def test_the_plan_file_flies_in_the_simulator_as_designed(fast_plan, tmp_path: Path) -> None:  # noqa: ANN001
    p = fast_plan
    files = write_plan(p, tmp_path / "plan", figures=False)
    assert {f.name for f in files} >= {"plan.csv", "maneuver.csv", "reference.csv", "plan.md", "plan.html", "plan.json"}
    doc = json.loads((tmp_path / "plan" / "plan.json").read_text())
    assert doc["targets"] == list(TARGETS) and doc["repeats"] == p.repeats
    md = (tmp_path / "plan" / "plan.md").read_text()
    assert all(t in md for t in TARGETS)
    html = (tmp_path / "plan" / "plan.html").read_text()
    assert html.startswith("<!DOCTYPE html>") and "Cn_r" in html
    # what `fdtool simulate --input plan.csv` flies: the planned perturbations about trim
    from fdtool.sim import simulate_flight

    T = p.duration_s
    flight = simulate_flight(aircraft(), str(tmp_path / "plan" / "plan.csv"), T, dt=p.maneuver.dt,
                             fidelity="linear").flight
    sig, _ = p.maneuver.repeated(p.repeats)
    for j, c in enumerate(p.maneuver.controls):
        u = np.asarray(flight[c].values)
        du = u - u[0]
        k = min(du.size, sig.shape[0])
        assert np.max(np.abs(du[:k] - sig[:k, j])) <= 1e-6 * max(np.max(np.abs(sig[:, j])), 1e-9)
    with pytest.raises(OutputExistsError):
        write_plan(p, tmp_path / "plan", figures=False)


def test_a_optimal_design_and_an_absolute_goal(today) -> None:  # noqa: ANN001
    p = plan(today, aircraft(), targets="Cn_r", sigma_goal="0.01", max_duration_s=20.0, criterion="a",
             settings=dataclasses.replace(FAST, record_lengths_s=(10.0,)))
    assert p.criterion == "A" and p.targets == ("Cn_r",) and p.goals == {"Cn_r": 0.01}
    pr = p.prediction("Cn_r")
    assert pr.planned < pr.today and pr.planned < pr.reference
    # A-criterion: σ²/goal² of the one target
    assert p.best.criterion == pytest.approx((p.best.target_stderr["Cn_r"] / 0.01) ** 2, rel=1e-9)


@pytest.mark.parametrize("kw, words", [
    ({"criterion": "E"}, "--criterion"),
    ({"sigma_goal": "ten"}, "--sigma-goal"),
    ({"sigma_goal": "-5%"}, "--sigma-goal"),
    ({"max_duration_s": 0}, "--max-duration"),
    ({"max_duration_s": "long"}, "--max-duration"),
    ({"targets": "Cn_x"}, "Cn_x"),
    ({"max_duration_s": 2.0}, "--max-duration 2"),
])
def test_bad_settings_are_one_line_config_errors(today, kw, words) -> None:  # noqa: ANN001
    args = {"targets": "Cn_r", "settings": FAST, **kw}
    with pytest.raises(ConfigError) as e:
        plan(today, aircraft(), **args)
    assert words in str(e.value) and "\n" not in str(e.value)


def test_missing_result_folder_is_a_reader_error(tmp_path: Path) -> None:
    with pytest.raises(ReaderError, match="no such result folder"):
        plan(tmp_path / "nowhere", aircraft(), targets="Cn_r")
    (tmp_path / "empty").mkdir()
    with pytest.raises((ReaderError, ConfigError)) as e:
        plan(tmp_path / "empty", aircraft(), targets="Cn_r")
    assert str(tmp_path / "empty") in str(e.value)
