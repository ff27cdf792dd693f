"""``fdtool plan``: from an identify result folder to the plan files; bad input as one line, exit 2."""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import pytest

from fdtool.cli.main import main
from fdtool.cli.plan import parse_amplitudes
from fdtool.errors import ConfigError
from tests.planning.flights import AIRCRAFT, fly_today

#: design-only (no rehearsal), two record lengths: what the command does, fast
FAST = ["--realizations", "0", "--max-duration", "30"]


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("flown")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fly_today(d, out_dir=d / "results")
    (folder,) = [p for p in (d / "results").iterdir() if p.is_dir()]
    return folder


def _run(argv: list[str], capsys) -> tuple[int, str, str]:  # noqa: ANN001
    try:
        main(argv)
        code = 0
    except SystemExit as e:
        code = int(e.code or 0)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
            for p in sorted(root.rglob("*"))}


def test_plan_writes_the_design_input_files_and_the_summary(result_dir: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "plan"
    code, so, se = _run(["plan", str(result_dir), "-a", str(AIRCRAFT), "--target", "Cn_r,CY_beta",
                         "--sigma-goal", "5%", *FAST, "-o", str(out)], capsys)
    assert code == 0, se
    assert so.startswith("plan: ") and "Cn_r" in so and "CY_beta" in so and "wrote" in so
    for name in ("plan.csv", "maneuver.csv", "reference.csv", "plan.md", "plan.html", "plan.json",
                 "figures/sigma.png", "plan.png"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "plan.json").read_text())
    assert doc["targets"] == ["Cn_r", "CY_beta"] and doc["sources"] and doc["duration_s"] <= 30.0
    html = (out / "plan.html").read_text()
    assert html.count("data:image/png;base64,") == 2  # self-contained: both figures embedded
    # the CSV is the format design-input writes: a time column and control columns with units
    header = [ln for ln in (out / "plan.csv").read_text().splitlines() if not ln.startswith("#")][0]
    assert header.startswith("time [s]") and "da [" in header and "dr [" in header
    # an existing plan is not overwritten silently
    before = _tree(out)
    code, _, se = _run(["plan", str(result_dir), "--target", "Cn_r", *FAST, "-o", str(out)], capsys)
    assert code == 2 and se.count("\n") == 1 and "--overwrite" in se and _tree(out) == before


A = ["-a", str(AIRCRAFT)]


@pytest.mark.parametrize("args, text", [
    (A + ["--target", "Cn_zz"], "Cn_zz"),
    (A + ["--target", "Cn_r", "--sigma-goal", "lots"], "--sigma-goal"),
    (A + ["--target", "Cn_r", "--amplitude", "da=x"], "--amplitude"),
    (A + ["--target", "Cn_r", "--max-duration", "-1"], "--max-duration"),
    (A + ["--target", "Cn_r", "--criterion", "Q"], "--criterion"),
    # the flight was identified with a config none in configs/ is (its sensors removed): say so
    (["--target", "Cn_r"], "--aircraft"),
])
def test_bad_options_are_one_line(result_dir: Path, tmp_path: Path, args: list[str], text: str, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "plan"
    code, _, se = _run(["plan", str(result_dir), *args, "--realizations", "0", "-o", str(out)], capsys)
    lines = [x for x in se.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("fdtool: error: ") and "Traceback" not in se, se
    assert text.lower() in lines[0].lower()
    assert not out.exists()


def test_missing_results_folder_is_one_line(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    code, _, se = _run(["plan", str(tmp_path / "none"), "--target", "Cn_r", "-o", str(tmp_path / "p")], capsys)
    assert code == 2 and se.count("\n") == 1 and "none" in se


def test_parse_amplitudes() -> None:
    assert parse_amplitudes("da=2,dr=3") == pytest.approx({"da": 0.03490658503988659, "dr": 0.05235987755982988})
    assert set(parse_amplitudes("1.5")) == {"de", "da", "dr", "dstab"}
    assert parse_amplitudes(None) == {} and parse_amplitudes(" ") == {}
    for bad in ("da=0", "da=1,da=2", "2,dr=3", "da=one"):
        with pytest.raises(ConfigError, match="--amplitude"):
            parse_amplitudes(bad)
