"""``fdtool.io.atomic`` is :mod:`fdtool.atomic` (moved to the core: the aircraft config and the
outputs write atomically too, and must not import the I/O package).  This name stays for one
release; it is the same module object, so patching one patches the other."""

import sys

from .. import atomic as _atomic

sys.modules[__name__] = _atomic
