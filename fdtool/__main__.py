"""``python -m fdtool``."""

from .cli.main import main

main()
