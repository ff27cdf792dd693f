"""``fdtool compat`` end to end on a CSV log, and its bad-input behaviour."""

from __future__ import annotations

import json
import warnings
from html import escape as html_escape
from pathlib import Path

import numpy as np

from fdtool.cli.main import main

from ._truth import DEG, make_flight

AIRCRAFT = """
[aircraft]
name = "testbed"
[geometry]
wing_area_m2 = 20.0
span_m = 10.0
chord_m = 2.0
[mass]
mass_kg = 3000.0
Ixx_kgm2 = 5000.0
Iyy_kgm2 = 8000.0
Izz_kgm2 = 12000.0
[sensors.alpha_vane]
position_m = [5.0, 0.4, 0.3]
[sensors.beta_vane]
position_m = [5.0, 0.0, -0.4]
"""


def _log(tmp: Path) -> tuple[Path, Path]:
    fl, _ = make_flight(21, duration_s=12.0, vane_alpha=(5.0, 0.4, 0.3), vane_beta=(5.0, 0.0, -0.4))
    deg = {"p", "q", "r", "phi", "theta", "psi", "alpha", "beta"}
    cols = ["time [s]"] + [f"{c} [{'deg/s' if c in 'pqr' else 'deg'}]" if c in deg else f"{c} [{fl[c].unit}]"
                           for c in fl.names]
    data = np.column_stack([fl.time] + [fl.values(c) / (DEG if c in deg else 1.0) for c in fl.names])
    log = tmp / "flight.csv"
    with open(log, "w") as f:
        f.write(",".join(cols) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.10g")
    cfg = tmp / "testbed.toml"
    cfg.write_text(AIRCRAFT)
    return log, cfg


def _run(args: list[str]) -> int:
    """Exit status of the console entry point (which returns normally on success)."""
    try:
        main(args)
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def test_compat_command_writes_outputs(tmp_path, capsys):
    log, cfg = _log(tmp_path)
    out = tmp_path / "out"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(out), "--segment", "0:12"]) == 0
    text = capsys.readouterr().out
    assert "q_bias" in text and "alpha_scale" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["compat.json", "compat.csv", "maneuvers.csv", "maneuvers.json", "outcome.json", "figures"])
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(
        ["compat_reconstruction.png", "compat_residuals.png", "timeline.png"])
    d = json.loads((out / "compat.json").read_text())
    rows = {r["parameter"]: r for r in d["parameters"]}
    q = rows["q_bias"]
    assert abs(q["value"] - 0.5 * DEG) < 3 * q["stderr"]
    a = rows["alpha_scale"]
    assert abs(a["value"] - 1.08) < 3 * a["stderr"]
    assert d["provenance"]["input_sha256"]
    assert d["info"]["lever_arms_m"]["alpha_vane"] == [5.0, 0.4, 0.3]
    header = (out / "compat.csv").read_text().splitlines()[0]
    assert header.startswith("parameter,value,stderr,ci_low,ci_high,significant,determined")
    # an existing output is never overwritten silently
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(out), "--overwrite", "--no-figures",
                 "--rate", "25"]) == 0
    assert not (out / "figures").exists()
    assert json.loads((out / "outcome.json").read_text())["summary"]["rate_hz"] == 25.0


def test_compat_command_bad_input(tmp_path, capsys):
    log, cfg = _log(tmp_path)
    assert _run(["compat", str(tmp_path / "nope.csv"), "--aircraft", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "nope.csv" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(tmp_path / "o"),
                 "--set", "compat.estimate=[\"zeta_bias\"]"]) == 2
    assert "zeta_bias" in capsys.readouterr().err
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(tmp_path / "o"), "--segment", "5:2"]) == 2
    assert "--segment" in capsys.readouterr().err
    # a log without rates: the error names the missing channels
    lines = log.read_text().splitlines()
    keep = [i for i, c in enumerate(lines[0].split(",")) if not c.startswith(("p ", "q ", "r "))]
    bad = tmp_path / "norates.csv"
    bad.write_text("\n".join(",".join(l.split(",")[i] for i in keep) for l in lines) + "\n")
    assert _run(["compat", str(bad), "--aircraft", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "'q'" in err or " q" in err
    assert not (tmp_path / "o").exists()


def test_compat_command_reader_options_and_model_settings(tmp_path, capsys):
    """read.dt reaches the reader (one a format does not take is a one-line error); --set selects the kinematic model."""
    log, cfg = _log(tmp_path)
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(tmp_path / "o"), "--set", "read.dt=0.02"]) == 2
    err = capsys.readouterr().err
    assert "dt" in err and "csv" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
    assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(tmp_path / "o"), "--set", "read.dt=-1"]) == 2
    assert "read" in capsys.readouterr().err
    out = tmp_path / "m"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert _run(["compat", str(log), "--aircraft", str(cfg), "--out", str(out), "--no-figures",
                     "--set", "compat.measured_states=[\"phi\", \"psi\"]", "--set", "compat.initial_states=\"fixed\"",
                     "--set", "compat.scale_convention=\"first_sample\""]) == 0
    d = json.loads((out / "compat.json").read_text())
    assert d["info"]["model"]["integrator"] == "ab3" and d["info"]["model"]["measured_states"] == ["phi", "psi"]
    assert all(r["fixed"] for r in d["initial_states"])
    assert "phi" not in d["info"]["outputs"] and "intervals" in capsys.readouterr().out


def test_report_shows_both_standard_errors_and_which_the_intervals_use(tmp_path):
    """The flight report's compat table has σ and the Cramér–Rao bound, and states the intervals' choice."""
    from fdtool.aircraft import load_aircraft
    from fdtool.pipeline import process_flight
    from fdtool.report.html import flight_report_context, render_flight_report
    from fdtool.settings import Settings

    log, cfg = _log(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        o = process_flight(log, cfg, Settings(), stop_after="compat")
    assert o.status == "ok", o.error
    html = render_flight_report(flight_report_context(o, Settings(), load_aircraft(cfg), figures=[]))
    section = html.split('<section id="compat">', 1)[1].split("</section>", 1)[0]
    assert "<th>σ</th><th>CRB</th>" in section
    crb = float(o.compat.table.set_index("parameter").loc["q_bias", "stderr_conventional"])
    assert f"{crb:.3g}" in section or f"{crb:.3e}" in section
    assert "σ and intervals: " + html_escape(o.compat.info["intervals"]).replace("&#x27;", "&#39;") in section
