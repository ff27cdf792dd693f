"""Sample flights (sample_data/*.truth.json) and their aircraft configs, identified once per session."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "sample_data"


def sample_flights() -> list[tuple[Path, Path, dict]]:
    """(log, aircraft config, truth) of every bundled sample flight."""
    from fdtool.aircraft import AircraftConfig

    configs = {}
    for c in sorted((REPO / "configs").glob("*.toml")):
        try:
            configs[c] = AircraftConfig.from_toml(c)
        except Exception:  # configs that are not aircraft (analysis settings)
            continue
    out = []
    for tf in sorted(SAMPLES.glob("*.truth.json")):
        log = Path(str(tf)[: -len(".truth.json")])
        if not log.exists():
            continue
        truth = json.loads(tf.read_text())
        cfg = truth.get("config") or truth.get("aircraft_config")
        path = (REPO / cfg) if isinstance(cfg, str) and (REPO / cfg).exists() else None
        if path is None:
            name = truth.get("aircraft")
            name = name.get("name") if isinstance(name, dict) else name
            cands = [c for c, ac in configs.items() if ac.name == name]
            # several aircraft configs of one aircraft name: the one named like the log
            # (configs/<flight id>.toml may also be an analysis-settings file: see analysis_settings)
            cands.sort(key=lambda c: (not log.name.startswith(c.stem), c.stem != log.name.split("_")[0], c.name))
            path = cands[0] if cands else None
        if path is not None:
            out.append((log, path, truth))
    return out


def analysis_settings(log: Path) -> Path | None:
    """The analysis-settings file of a sample flight: ``configs/<flight id>.toml`` when that file
    is a settings file (not an aircraft config), e.g. ``configs/f4_failure.toml``."""
    from fdtool.settings import Settings

    path = REPO / "configs" / f"{log.name.split('.')[0]}.toml"
    if not path.is_file():
        return None
    try:
        Settings.from_toml(path)
    except Exception:  # an aircraft config named like the flight
        return None
    return path


@pytest.fixture(scope="session")
def samples() -> list[tuple[Path, Path, dict]]:
    s = sample_flights()
    if not s:
        pytest.skip("no sample flights in sample_data/ yet")
    return s


def _identify(args: list[str]) -> int:
    """``fdtool identify ARGS`` in this process; the exit status."""
    from fdtool.cli.main import main

    try:
        main(args)
    except SystemExit as e:
        return int(e.code or 0)
    return 0


_IDENTIFIED: dict[str, tuple[Path, Path, dict, int]] = {}


def identify_samples(root: Path) -> dict[str, tuple[Path, Path, dict, int]]:
    """Every sample flight through `fdtool identify` (the CLI; two flights at a time, each its own
    command line as a user would run it) into ``root``, once per test session (the pipeline and
    the regression tests share the results): flight id -> (results dir, log, truth, exit status)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    if _IDENTIFIED:
        return _IDENTIFIED
    samples = sample_flights()
    argv = [["identify", str(log), "--aircraft", str(cfg), "--out", str(root), "-q"] for log, cfg, _ in samples]
    with ProcessPoolExecutor(2, mp_context=mp.get_context("fork")) as ex:
        codes = list(ex.map(_identify, argv))
    _IDENTIFIED.update({log.name.split(".")[0]: (root / log.name.split(".")[0], log, truth, code)
                        for (log, cfg, truth), code in zip(samples, codes)})
    return _IDENTIFIED


@pytest.fixture(scope="session")
def identified(samples, tmp_path_factory) -> dict[str, tuple[Path, Path, dict, int]]:
    """See :func:`identify_samples`."""
    return identify_samples(tmp_path_factory.mktemp("identify"))


@pytest.fixture(scope="session")
def identified_with_settings(samples, tmp_path_factory) -> dict[str, tuple[Path, Path, dict, int]]:
    """The sample flights that have their own analysis settings (:func:`analysis_settings`),
    identified with them (``fdtool identify LOG --aircraft CFG --settings configs/<id>.toml``)
    as a flight-test engineer would analyse them: flight id -> (results dir, log, truth, exit status)."""
    root = tmp_path_factory.mktemp("identify-settings")
    out = {}
    for log, cfg, truth in samples:
        st = analysis_settings(log)
        if st is None:
            continue
        code = _identify(["identify", str(log), "--aircraft", str(cfg), "--settings", str(st), "--out", str(root),
                          "-q", "--set", "report.figures=false"])
        fid = log.name.split(".")[0]
        out[fid] = (root / fid, log, truth, code)
    return out
