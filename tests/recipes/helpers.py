"""The reproductions' one command lines, read from ``configs/recipes/README.md`` and run as a user would."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

from click.testing import CliRunner

REPO = Path(__file__).resolve().parents[2]
RECIPES = REPO / "configs" / "recipes"


def readme_command(heading: str) -> str:
    """The command of the fenced ``sh`` block directly under ``## <heading>`` (continuation lines joined)."""
    text = (RECIPES / "README.md").read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(heading)}\s*\n+```sh\n(.*?)```", text, flags=re.S | re.M)
    assert m, f"no ```sh block directly under '## {heading}' in configs/recipes/README.md"
    return " ".join(line.rstrip("\\").strip() for line in m.group(1).strip().splitlines())


def run_readme_command(heading: str, flight_data: Path, out: Path) -> Path:
    """Run the README command (its ``../shared/flight-data`` and ``--out DIR`` replaced) from the repository."""
    args = shlex.split(readme_command(heading))
    assert args[0] == "fdtool"
    args = [a.replace("../shared/flight-data", str(flight_data)) for a in args[1:]]
    i = args.index("--out")
    args[i + 1] = str(out)
    args = [str(REPO / a) if a.startswith("configs/") else a for a in args]
    from fdtool.cli.main import cli

    res = CliRunner().invoke(cli, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return out
