"""The command line's boundaries: matplotlib's cache outside the home folder, OS errors as one line."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from fdtool.cli.main import main, matplotlib_config_dir


def test_matplotlib_cache_is_fdtools_own_and_not_under_home(tmp_path: Path) -> None:
    home, cache = tmp_path / "home", tmp_path / "cache"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("MPLCONFIGDIR", "XDG_CACHE_HOME", "XDG_CONFIG_HOME")}
    env.update(HOME=str(home), FDTOOL_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    # design-input draws a figure (matplotlib builds its font cache on first use)
    r = subprocess.run([sys.executable, "-m", "fdtool.cli.main", "design-input", "--axes", "de", "--duration", "4",
                        "--fmax", "1", "-o", str(tmp_path / "in.csv")], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "in.png").is_file()
    assert list(home.rglob("*")) == [], "something was written under the home folder"
    assert any((cache / "matplotlib").glob("fontlist*.json"))
    assert (cache / "matplotlib").stat().st_mode & 0o077 == 0  # private


def test_default_cache_folder(monkeypatch, tmp_path: Path) -> None:  # noqa: ANN001
    monkeypatch.delenv("FDTOOL_CACHE_DIR", raising=False)
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path))
    d = matplotlib_config_dir()
    assert d == tmp_path / f"fdtool-{os.getuid()}" / "matplotlib" and d.is_dir()
    # a link planted in its place (another user's trap) is not used
    (tmp_path / "trap").mkdir()
    os.rmdir(d)
    os.symlink(tmp_path / "trap", d)
    assert matplotlib_config_dir() is None


def test_os_error_is_one_line_exit_2(monkeypatch, capsys) -> None:  # noqa: ANN001
    import errno

    import fdtool.cli.info as info_mod

    def broken(*a, **k):  # noqa: ANN002, ANN003
        raise OSError(errno.EIO, "Input/output error", "/mnt/disk/log.mcap")

    monkeypatch.setattr("fdtool.io.summary.info", broken)
    assert info_mod  # imported so that the command resolves now
    with pytest.raises(SystemExit) as e:
        main(["info", "whatever.mcap"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err == "fdtool: error: /mnt/disk/log.mcap: Input/output error\n"


def test_usage_errors_are_one_line(capsys) -> None:  # noqa: ANN001
    with pytest.raises(SystemExit) as e:
        main(["identify", "x.mcap", "--out", "o"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "--aircraft" in err and err.startswith("fdtool: error: ")
