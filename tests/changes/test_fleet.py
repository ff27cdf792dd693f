"""Fleet history: ``blend_results`` and ``fdtool blend`` (atomic, resumable)."""

import json
import warnings
from pathlib import Path

import pytest
from click.testing import CliRunner

from fdtool.changes import blend_results, load_fleet_state
from fdtool.errors import ConfigError, ReaderError

REPO = Path(__file__).resolve().parents[2]
F4 = REPO / "configs" / "f4.toml"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    from fdtool.pipeline import process_flight
    from fdtool.settings import Settings

    root = tmp_path_factory.mktemp("results")
    s = Settings.from_toml(None, {"report.figures": False, "report.html": False})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in ("f4_doublets.mcap", "f4_failure.mcap"):
            assert process_flight(REPO / "sample_data" / name, F4, s, root).ok
    return root


def test_blend_is_resumable_and_sharpens(results, tmp_path):
    out = tmp_path / "fleet.json"
    first = blend_results([results / "f4_doublets"], F4, out)
    assert first.added == ("f4_doublets",) and out.exists()
    st1 = load_fleet_state(out).state
    v1, s1 = st1.value("Cm:Cm_alpha")
    # the prior (config [aero], 30 %) and the flight: σ well below the prior's 0.12
    assert s1 < 0.01 and v1 == pytest.approx(-0.4, abs=0.03)
    before = out.read_bytes()
    again = blend_results([results / "f4_doublets"], F4, out)
    assert again.added == () and again.skipped == ("f4_doublets",)
    assert out.read_bytes() == before  # nothing done, nothing written
    both = blend_results([results], F4, out)  # the root: both flights, the first skipped
    assert both.added == ("f4_failure",) and both.skipped == ("f4_doublets",)
    st2 = load_fleet_state(out).state
    assert st2.n_updates == st1.n_updates + 1
    assert st2.time_s == pytest.approx(82.0 + 40.0, abs=0.1)  # flight time accumulated
    d = json.loads(out.read_text())
    assert d["format"] == "fdtool-blend" and [f["flight_id"] for f in d["flights"]] == ["f4_doublets", "f4_failure"]


def test_blend_refuses_other_aircraft_method_and_bad_files(results, tmp_path):
    out = tmp_path / "fleet.json"
    blend_results([results / "f4_doublets"], F4, out)
    with pytest.raises(ConfigError, match="method"):
        blend_results([results / "f4_doublets"], F4, out, method="fd")
    with pytest.raises(ConfigError, match="aircraft"):
        blend_results([results / "f4_doublets"], REPO / "configs" / "aerosonde.toml", out)
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ReaderError, match="not an fdtool blended-state file"):
        blend_results([results / "f4_doublets"], F4, bad)


def test_blend_cli(results, tmp_path, capsys):
    from fdtool.cli.main import cli, main

    out = tmp_path / "state.json"
    r = CliRunner().invoke(cli, ["blend", str(results / "f4_doublets"), "--aircraft", str(F4), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "1 flight(s) blended" in r.output and "Cm:Cm_alpha" in r.output
    with pytest.raises(SystemExit) as e:
        main(["blend", str(tmp_path / "missing"), "--aircraft", str(F4), "--out", str(out)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "no such results folder" in err and "Traceback" not in err
