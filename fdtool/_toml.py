"""TOML reading (stdlib tomllib or tomli) and a small writer for fdtool's own files."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any, Mapping

from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on 3.10 only
    import tomli as tomllib


#: largest config or settings file read, bytes (the reference aircraft configs are a few KB;
#: a bound keeps /dev/zero or a wrong multi-gigabyte file from filling the memory)
MAX_TOML_BYTES = 16 << 20


def check_config_file(path: str | Path, what: str = "config") -> Path:
    """``path`` if it is a regular file of at most :data:`MAX_TOML_BYTES`, else a one-line ConfigError.

    Checked before the file is opened: a named pipe would block the read for ever and
    a device would never end; a link loop is named as such (``Path.exists`` says
    False for it, which would read as "not found").
    """
    import stat

    from ._paths import checked_stat, special_kind

    p = Path(path)
    if not os.path.lexists(p):
        raise ConfigError(f"{what} file not found: {p}")
    st = checked_stat(p, ConfigError, f"{what} file")
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{what} path is a directory, not a file: {p}")
    if special_kind(st):
        raise ConfigError(f"{what} file {p}: not a regular file (a {special_kind(st)})")
    if st.st_size > MAX_TOML_BYTES:
        raise ConfigError(f"{what} file {p}: {st.st_size} bytes, larger than any config "
                          f"({MAX_TOML_BYTES >> 20} MiB at most)")
    return p


def load_toml(path: str | Path, what: str = "config") -> dict[str, Any]:
    """Read a TOML file; errors name the file and the problem in one line."""
    p = check_config_file(path, what)
    try:
        with p.open("rb") as f:
            return tomllib.loads(f.read(MAX_TOML_BYTES + 1).decode("utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML: {' '.join(str(e).split())}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a text (TOML) file") from None
    except OSError as e:
        raise ConfigError(f"{what} file {p}: {e.strerror or e}") from None
    except RecursionError:  # thousands of nested arrays or inline tables
        raise ConfigError(f"{p}: not valid TOML: nested too deeply") from None


def loads_toml(text: str, where: str = "<string>") -> dict[str, Any]:
    """Parse TOML text."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{where}: not valid TOML: {e}") from None


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    if hasattr(v, "item"):  # numpy scalar
        return _value(v.item())
    raise ConfigError(f"cannot write {type(v).__name__} to TOML")


def _key(k: str) -> str:
    import re

    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _value(k)


def dumps_toml(data: Mapping[str, Any]) -> str:
    """Write nested mappings as TOML (tables for mappings, inline values otherwise)."""
    lines: list[str] = []

    def emit(table: Mapping[str, Any], prefix: str) -> None:
        scalars = {k: v for k, v in table.items() if not isinstance(v, Mapping)}
        subs = {k: v for k, v in table.items() if isinstance(v, Mapping)}
        if prefix and (scalars or not subs):
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{_key(k)} = {_value(v)}")
        if prefix and (scalars or not subs):
            lines.append("")
        for k, v in subs.items():
            emit(v, f"{prefix}.{_key(k)}" if prefix else _key(k))

    emit(data, "")
    return "\n".join(lines).rstrip() + "\n"
