"""``analyse_changes`` on the sample flights: the F-4 stabilator failure and a healthy flight."""

import math
import re
import warnings
from pathlib import Path

import pytest

from fdtool.changes import ChangeSettings, analyse_changes
from fdtool.report.truth import comparable_truth

REPO = Path(__file__).resolve().parents[2]
NONDIM = re.compile(r"^(CX|CZ|CL|CD|CY|Cl|Cm|Cn)_(alpha|beta|p|q|r|de|da|dr|de_left|de_right)$")


def _processed(name):
    from fdtool.pipeline import process_flight
    from fdtool.settings import Settings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return process_flight(REPO / "sample_data" / name, REPO / "configs" / "f4.toml", Settings(), None)


@pytest.fixture(scope="module")
def failure():
    import json

    from fdtool.aircraft import load_aircraft

    o = _processed("f4_failure.mcap")
    ac = load_aircraft(REPO / "configs" / "f4.toml")
    truth = json.loads((REPO / "sample_data" / "f4_failure.mcap.truth.json").read_text())
    return o, ac, analyse_changes(o.flight, ac, o.segments), truth


def _check(results, truth, chord):
    checked, bad = 0, []
    for r in results:
        true = comparable_truth(truth, list(r.table.names), chord)
        for name, v, s in zip(r.table.names, r.table.values, r.table.stderr):
            if not NONDIM.match(name) or true.get(name) is None or s > abs(v):  # poorly determined
                continue
            checked += 1
            if abs(v - true[name]) > 4 * s:
                bad.append(f"{r.model}/{r.method} {name}: {v:.4g} ± {s:.2g}, truth {true[name]:.4g}")
    return checked, bad


def test_failure_sample_change_found_at_15_s(failure):
    o, ac, a, truth = failure
    assert a.changed and len(a.changes) == 1
    c = a.changes[0]
    assert c.time.low - 0.05 <= 15.0 <= c.time.high + 0.05
    assert c.surface == "de_left" and "stuck at 2.0 deg" in c.how
    assert c.t_alarm <= 18.5 + 3.0  # within 3 s of the end of the first maneuver after it
    assert a.verdict.startswith("changed at t = 15.0")
    moved = {p for _, p, *_ in c.parameters}
    assert {"Cm_alpha", "Cm_q"} <= moved


def test_failure_sample_before_after_tables_cover_their_truths(failure):
    """Every well-determined nondimensional derivative within 4σ of its truth (the project's
    truth-recovery criterion): before against ``derivatives``, after against the last failure's
    ``derivatives_post`` (:func:`fdtool.report.truth.comparable_truth`, as the pipeline's truth test);
    the after models carry the stabilator sides separately."""
    o, ac, a, truth = failure
    post = dict(truth, derivatives=dict(truth["failures"][-1]["derivatives_post"]), failures=[])
    # as tests/pipeline does for failure flights: after the failure no α̇ folding with the chord
    # (the truth's dimensional α̇ row is the one before the failure); body-axis CX, CZ have no truth
    nb, bad_b = _check(a.before, dict(truth, failures=[]), ac.chord_m)
    na, bad_a = _check(a.after, post, None)
    assert nb >= 5 and na >= 5
    assert not bad_b, bad_b
    assert not bad_a, bad_a
    assert any("Cm_de_right" in r.table.names for r in a.after)
    assert all(all(s[1] <= 15.0 for s in r.segments) for r in a.before)
    assert all(all(s[0] >= 15.0 for s in r.segments) for r in a.after)


def test_failure_probability_and_blend(failure):
    o, ac, a, truth = failure
    fp = {f.surface: f for f in a.failure_probability}
    assert "de" in fp
    # the theoretical model for a new servo over 40 s is Φ(−50) ≈ 0.  Cm_de of the sides' mean is
    # unchanged by the stuck side (de = mean of the sides doubles the right's), but a stuck side has
    # no control power: the empirical model says failed from the split on, and with the blended σ
    # well inside the tolerance the combined probability follows it
    f = fp["de"]
    assert max(f.p_theoretical) < 1e-12
    assert all(f.p_empirical[f.t < 15.0] == 0.0) and all(f.p_empirical[f.t >= 15.0] == 1.0)
    assert all(f.p[f.t >= 15.0] > 0.9) and all(f.p[f.t < 15.0] < 1e-9)
    t, v, s = a.blend.series("Cm_alpha")
    assert t.size >= 2 and v[-1] == pytest.approx(-0.24, abs=0.02)  # reset at the change
    assert a.to_dict()["changes"][0]["surface"] == "de_left"


def test_healthy_sample_reports_no_change():
    from fdtool.aircraft import load_aircraft

    o = _processed("f4_doublets.mcap")
    a = analyse_changes(o.flight, load_aircraft(REPO / "configs" / "f4.toml"), o.segments,
                        changes=ChangeSettings())
    assert not a.changed and a.before == () and a.after == ()
    assert a.verdict.startswith("no change found")
    assert len(a.maneuver_estimates) >= 8
    assert not math.isnan(a.n_tests)


def test_bad_change_settings_name_the_setting():
    from fdtool.errors import ConfigError

    with pytest.raises(ConfigError, match="changes.false_alarm"):
        ChangeSettings(false_alarm=1.5)
    with pytest.raises(ConfigError, match="unknown setting"):
        ChangeSettings.from_dict({"nope": 1})
