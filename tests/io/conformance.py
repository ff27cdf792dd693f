"""The reader conformance check the tests use: the package's public one (:mod:`fdtool.io.conformance`)."""

from fdtool.io.conformance import META_KEYS, check_reader

__all__ = ["META_KEYS", "check_reader"]
