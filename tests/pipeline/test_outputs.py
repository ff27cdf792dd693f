"""Result folders: the flight-id rule and confinement to ``--out`` (issue 13: ``..csv`` replaced ``--out``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fdtool.errors import OutputError
from fdtool.outputs import MAX_ID_BYTES, flight_folder, safe_flight_id
from fdtool.pipeline import flight_id_of, process_flight
from fdtool.settings import Settings

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["f4_doublets", "camp_00", "b747_lateral", "flight 12", "run-3.b", "Vol_été"])
def test_ordinary_ids_unchanged(name: str) -> None:
    assert safe_flight_id(name) == name


@pytest.mark.parametrize("raw, safe", [
    ("", "flight"), (".", "flight"), ("..", "flight"), ("...", "flight"), (None, "flight"),
    (".hidden", "hidden"), ("../../etc", "_.._etc"), ("..hidden/..", "hidden_.."), ("a/b", "a_b"), ("a\\b", "a_b"),
    ("tab\there", "tab_here"), ("nul\x00", "nul_"), ("esc\x1b[31m", "esc_[31m"), ("c1\x85", "c1_"),
    ("  spaced  ", "spaced"), ("/abs", "_abs"),
])
def test_unsafe_ids_made_safe(raw, safe) -> None:  # noqa: ANN001
    s = safe_flight_id(raw)
    assert s == safe
    assert s and not s.startswith(".") and "/" not in s and s not in (".", "..")


def test_long_ids_are_cut_on_a_character_boundary() -> None:
    s = safe_flight_id("é" * 300)
    assert len(s.encode()) <= MAX_ID_BYTES and s == "é" * (MAX_ID_BYTES // 2)


def test_ids_of_dotted_file_names() -> None:
    assert flight_id_of("/x/..csv") == "flight" and flight_id_of("/x/...csv") == "flight"
    assert flight_id_of("/x/f4_doublets.mcap") == "f4_doublets"


def test_destination_confined_to_out(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    assert flight_folder(out, "f1") == out / "f1"
    assert flight_folder(out, "..") == out / "flight"
    (tmp_path / "elsewhere").mkdir()
    (out / "escape").symlink_to(tmp_path / "elsewhere")
    (out / "other").mkdir()
    (out / "alias").symlink_to(out / "other")
    for name in ("escape", "alias"):
        with pytest.raises(OutputError, match="not a folder directly in --out"):
            flight_folder(out, name)
    # --out itself may be reached through a link: its resolved form is the reference
    (tmp_path / "via").symlink_to(out)
    assert flight_folder(tmp_path / "via", "f1") == tmp_path / "via" / "f1"


def _sample_csv(d: Path, name: str) -> Path:
    import shutil

    p = d / name
    shutil.copy(REPO / "sample_data" / "b747_lateral.csv", p)
    return p


QUICK = Settings.from_toml(None, {"compat.enabled": False, "report.figures": False, "report.html": False,
                                  "estimation.methods": ["ee"]})


@pytest.mark.slow
def test_dot_named_logs_never_touch_out_or_its_parent(tmp_path: Path) -> None:
    """The issue's case: ``..csv`` (id ``.``) with overwrite replaced the whole ``--out``; ``...csv``
    (id ``..``) targeted its parent.  Now both are the flight ``flight`` inside ``--out``."""
    out = tmp_path / "out"
    (out / "other_flight").mkdir(parents=True)
    (out / "other_flight" / "outcome.json").write_text("{}")
    (tmp_path / "beside").write_text("keep")
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("..csv", "...csv"):
        o = process_flight(_sample_csv(logs, name), "b747", QUICK, out, overwrite=True)
        assert o.status == "ok", o.error
        assert o.flight_id == "flight" and Path(o.out_dir) == out / "flight"
    assert sorted(p.name for p in out.iterdir()) == ["flight", "other_flight"]
    assert (out / "other_flight" / "outcome.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["beside", "logs", "out"]


def test_id_from_inside_the_file_is_made_safe(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """An id stored in the log (MCAP metadata, a CSV folder name) cannot leave ``--out`` either."""
    import fdtool.pipeline as pl

    real = pl.read

    def read(path, **kw):  # noqa: ANN001, ANN003
        return real(path, **kw).with_meta(flight_id="../../escaped")

    monkeypatch.setattr(pl, "read", read)
    o = process_flight(_sample_csv(tmp_path, "x.csv"), "b747", QUICK.replace(), tmp_path / "out")
    assert o.status == "ok" and o.flight_id == "_.._escaped"
    assert (tmp_path / "out" / "_.._escaped" / "outcome.json").is_file()
    assert not (tmp_path.parent / "escaped").exists()
