"""The plugin surface: a third-party package adds a log format (``fdtool.readers``) and a subcommand
(``fdtool.commands``) through entry points; the public conformance check judges its reader.

The package is a tiny fake distribution written into a temporary folder (a module and its
``.dist-info`` with ``entry_points.txt``) and put on ``sys.path``, as ``pip install`` would.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fdtool.cli.main import main
from fdtool.errors import ReaderError
from fdtool.io import read, registry
from fdtool.io.conformance import ConformanceError, check_reader

PLUGIN = '''
"""A text format: a "FAKE1" line, then "time_s,q_deg_s" rows."""
from pathlib import Path

import click
import numpy as np

from fdtool.io import RawChannel, build_flight, sha256_file
from fdtool.io.registry import Format

FORMAT = Format("fake", suffixes=(".fake",), reader="fdtool_fake:read_fake", magic=(b"FAKE1",))
NOT_A_FORMAT = "fake2"
#: a reader that breaks the contract: it says its files are "fake" ones, and gets their flight id wrong
BAD = Format("badfake", suffixes=(".bfk",), reader="fdtool_fake:read_bad")


def read_fake(path, shift=0.0):
    rows = np.loadtxt(Path(path), delimiter=",", skiprows=1, ndmin=2)
    t = rows[:, 0] + shift
    return build_flight([RawChannel("q", t, rows[:, 1], "deg/s")], fmt="fake", path=path,
                        sha256=sha256_file(path), time_unit="s", options={"shift": shift})


def read_bad(path):
    return read_fake(path).with_meta(flight_id="someone_else")


@click.command("hello")
@click.argument("name")
def hello(name):
    """Say hello (a plugin's subcommand)."""
    click.echo(f"hello {name} from a plugin")
'''

ENTRY_POINTS = """
[fdtool.readers]
fake = fdtool_fake:FORMAT
badfake = fdtool_fake:BAD
{extra}
[fdtool.commands]
hello = fdtool_fake:hello
"""


@pytest.fixture()
def plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Install the fake distribution ``fdtool-fake`` on ``sys.path`` for one test."""
    def install(extra: str = "") -> Path:
        site = tmp_path / "site"
        site.mkdir(exist_ok=True)
        (site / "fdtool_fake.py").write_text(textwrap.dedent(PLUGIN))
        info = site / "fdtool_fake-0.1.dist-info"
        info.mkdir(exist_ok=True)
        (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fdtool-fake\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(ENTRY_POINTS.format(extra=extra))
        monkeypatch.syspath_prepend(str(site))
        monkeypatch.delitem(sys.modules, "fdtool_fake", raising=False)
        registry.formats(refresh=True)
        return site

    yield install
    monkeypatch.undo()
    sys.modules.pop("fdtool_fake", None)
    registry.formats(refresh=True)


def _fake_log(path: Path) -> Path:
    t = np.arange(0.0, 2.0, 0.1)
    path.write_text("FAKE1\n" + "".join(f"{a:.3f},{np.sin(a):.6f}\n" for a in t))
    return path


def test_plugin_format_is_read_and_conforms(plugin, tmp_path: Path) -> None:
    plugin()
    assert "fake" in registry.formats() and "csv" in registry.formats()
    log = _fake_log(tmp_path / "flight.fake")
    f = check_reader(log, "fake")
    assert f.meta["format"] == "fake" and f["q"].unit == "deg/s"
    np.testing.assert_allclose(f["q"].values, np.sin(np.arange(0.0, 2.0, 0.1)), atol=1e-6)
    # sniffed by its own magic bytes when the suffix says nothing
    other = _fake_log(tmp_path / "flight.dat")
    assert read(other).meta["format"] == "fake"


def test_conformance_names_the_rule_a_reader_breaks(plugin, tmp_path: Path) -> None:
    plugin()
    log = _fake_log(tmp_path / "shifted.fake")
    # a shifted clock is fine (times are from the flight start) ...
    check_reader(log, "fake", shift=5.0)
    # ... but a reader that does not record its own format name breaks the contract, and the error says which rule
    bad = _fake_log(tmp_path / "shifted.bfk")
    with pytest.raises(ConformanceError, match=r"shifted.bfk \(badfake\): meta\['format'\] is 'fake'"):
        check_reader(bad, "badfake")


def test_without_the_plugin_the_format_is_unknown(tmp_path: Path) -> None:
    log = _fake_log(tmp_path / "flight.fake")
    assert "fake" not in registry.formats(refresh=True)
    with pytest.raises(ReaderError, match="unknown format"):
        read(log)


def test_broken_or_clashing_plugins_are_ignored_with_a_warning(plugin) -> None:
    with pytest.warns(Warning) as rec:
        plugin("fake2 = fdtool_fake:NOT_A_FORMAT\ncsv = fdtool_fake:FORMAT\nmissing = fdtool_fake:nope")
    msgs = " ".join(str(w.message) for w in rec)
    assert "'fake2'" in msgs and "'csv'" in msgs and "'missing'" in msgs
    known = registry.formats()
    assert "fake" in known and "fake2" not in known and known["csv"] is registry.BUILTIN["csv"]


def test_plugin_subcommand(plugin, capsys: pytest.CaptureFixture) -> None:
    plugin()
    main(["hello", "world"])
    assert capsys.readouterr().out == "hello world from a plugin\n"
    main(["--help"])
    assert "hello" in capsys.readouterr().out
