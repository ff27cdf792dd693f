"""``accommodate()``: options, defaults, verdicts and errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fdtool.accommodation import accommodate, control_mixer, parse_failures
from fdtool.errors import ConfigError, ReaderError

from . import seed003 as s3


def test_seed_cases_through_accommodate() -> None:
    """The config's printed model gives the kernels' numbers, with the limits' verdicts."""
    r = accommodate("b747", "dr:stuck=-5.7deg", slow="dstab", samples=0)
    mx = control_mixer(s3.B[:, [1]], [math.radians(-5.7)], s3.B[:, [2]], s3.A)
    assert r.methods["mixer"].command("dstab").value == pytest.approx(mx.u2[0], rel=1e-12)
    assert not r.methods["mixer"].accepted  # residual ~1, bank angle diverges
    pi = r.methods["pi"]
    assert math.degrees(pi.command("dstab").value) == pytest.approx(-29.51, abs=0.01)
    assert r.tracked == ("p",)
    # -29.5 deg is beyond the assumed +-10 deg of the config: the regulator's answer is infeasible
    assert pi.feasible is False and not pi.accepted
    chk = next(c for c in pi.checks if c.name == "dstab")
    assert chk.margin == pytest.approx(math.radians(-19.51), abs=1e-4)
    a = accommodate("b747", "da:stuck=0.1rad", slow="dstab", samples=0)
    assert a.methods["mixer"].accepted and a.methods["pi"].accepted
    assert a.methods["mixer"].extra["residual_ratio"].value < 0.05
    d = json.loads(json.dumps(a.to_dict(), allow_nan=False))  # strict JSON, every number SI with σ
    assert d["methods"]["mixer"]["commands"][0]["value"] == pytest.approx(a.methods["mixer"].command("dstab").value)
    assert d["model"]["B"][1][0] == 0.210 and d["uncertainty"]["n_samples"] == 0


def test_defaults_slow_and_tracking() -> None:
    r = accommodate("b747", "dr:stuck=-1deg", samples=0)
    assert r.slow == ("da", "dstab")  # every healthy surface
    assert r.tracked == ("p", "phi")  # roll rate first, then wings level (p and r together cannot be held)
    assert abs(r.methods["pi"].state("phi").value) < 1e-12


def test_responses_end_where_the_steady_states_say() -> None:
    r = accommodate("b747", "da:stuck=0.1rad", slow="dstab", samples=0, duration_s=2000.0, dt=0.5)
    for case, method in (("mixer", "mixer"), ("pi", "pi")):
        want = np.array([q.value for q in r.methods[method].trim])
        assert np.allclose(r.responses.final(case), want, rtol=1e-3, atol=1e-6), case
    assert set(r.responses.cases) == {"failure", "mixer", "pi", "pi_loop"}


def test_one_method_only() -> None:
    r = accommodate("b747", "da:stuck=0.1rad", slow="dstab", method="mixer", samples=0)
    assert set(r.methods) == {"mixer"} and "pi_loop" not in r.responses.cases


@pytest.mark.parametrize("kw, match", [
    (dict(failure="da:stuck=0.1"), "unit, rad or deg"),
    (dict(failure="da:loss=0.5"), "only 'stuck'"),
    (dict(failure="de:stuck=1deg"), "no input 'de'"),
    (dict(failure="da:stuck=1deg", slow="da"), "stuck effector"),
    (dict(failure="da:stuck=1deg", slow="dstab", track="p,phi"), "tracked outputs but 1 slow"),
    (dict(failure="da:stuck=1deg", slow="dstab", track="gamma"), "cannot be formed"),
    (dict(failure="da:stuck=1deg", method="lqr"), "use mixer, pi or both"),
    (dict(failure="da:stuck=1deg", Q=[1, 2, 3]), "PI weight Q"),
    (dict(failure="da:stuck=1deg", samples=-1), "samples"),
    (dict(failure="da:stuck=1deg", estimates="ml"), "estimates"),
    (dict(failure="da:stuck=1deg;da:stuck=2deg"), "twice"),
])
def test_bad_options(kw: dict, match: str) -> None:
    kw = {"slow": "dstab", "samples": 0, **kw}
    failure = kw.pop("failure")
    with pytest.raises(ConfigError, match=match):
        accommodate("b747", failure, **kw)


def test_failure_specs() -> None:
    (f,) = parse_failures("dr:stuck=-5.7deg")
    assert f.name == "dr" and f.position == pytest.approx(math.radians(-5.7))
    a, b = parse_failures("da:stuck=0.1rad; throttle:stuck=60%")
    assert a.position == 0.1 and b.position == pytest.approx(0.6)
    (t,) = parse_failures("thrust_diff:stuck=-10kN")
    assert t.position == -1e4
    with pytest.raises(ConfigError, match="force"):
        parse_failures("thrust_diff:stuck=3deg")


def test_missing_source() -> None:
    with pytest.raises(ReaderError, match="no such file"):
        accommodate("no/such/result", "da:stuck=1deg")
