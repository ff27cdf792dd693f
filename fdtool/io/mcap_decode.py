"""MCAP decoding: a channel's collected payloads to numeric columns and text fields.

One job: decode the payloads of one channel: fixed-layout ROS 2 CDR through a
numpy structured dtype, JSON in one parse, anything else message by message
with the library's decoders; then flatten the decoded messages into columns
by field path.
"""

from __future__ import annotations

import gc
import json
import warnings
from typing import Any, Sequence

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ._common import lazy_import, stdout_to_stderr
from .mcap_collect import _Collected

# --------------------------------------------------------------------------- loading JSON
def _json_loads() -> Any:
    try:
        import orjson  # optional: 3-5x faster than json

        return orjson.loads
    except ImportError:
        return json.loads


# --------------------------------------------------------------------------- flattening
def _flatten_value(v: Any, path: str, out: dict[str, Any]) -> None:
    """Flatten a decoded message (dict, list, ROS dynamic object, protobuf message) into ``out``."""
    if isinstance(v, bool):
        out[path] = float(v)
    elif isinstance(v, (int, float)):
        out[path] = v
    elif v is None:
        out[path] = None
    elif isinstance(v, str):
        out[path] = v
    elif isinstance(v, dict):
        for k, x in v.items():
            _flatten_value(x, f"{path}.{k}" if path else str(k), out)
    elif isinstance(v, (list, tuple, bytes, bytearray, np.ndarray)):
        for i, x in enumerate(v):
            _flatten_value(x, f"{path}[{i}]", out)
    elif hasattr(v, "DESCRIPTOR") and hasattr(v.DESCRIPTOR, "fields"):  # protobuf message
        for fd in v.DESCRIPTOR.fields:
            x = getattr(v, fd.name)
            rep = getattr(fd, "is_repeated", None)  # protobuf >= 6; older versions have 'label'
            if rep is None:
                rep = getattr(fd, "label", 0) == 3
            if rep:
                x = list(x)
            _flatten_value(x, f"{path}.{fd.name}" if path else fd.name, out)
    elif hasattr(v, "__slots__"):  # mcap_ros2 dynamic message
        for k in v.__slots__:
            _flatten_value(getattr(v, k), f"{path}.{k}" if path else k, out)
    else:
        out[path] = str(v)


def _columnise(objs: Sequence[Any]) -> tuple[dict[str, np.ndarray], dict[str, str], dict[str, np.ndarray]]:
    """Columns of decoded messages (float64), their text fields, and masks of missing entries.

    A message that lacks a field, or holds null in it, has no sample there: the
    column is NaN at that message and its mask (only for columns with a missing
    entry) True, so that a NaN the message did carry stays a NaN sample.
    """
    n = len(objs)
    if n == 0:
        return {}, {}, {}
    first: dict[str, Any] = {}
    _flatten_value(objs[0], "", first)
    if isinstance(objs[0], dict):
        fast = _columnise_dicts(objs, first)
        if fast is not None:
            return fast
    # general: flatten each message; fields may come and go
    cols: dict[str, np.ndarray] = {}
    have: dict[str, np.ndarray] = {}
    text: dict[str, str] = {}
    for i, o in enumerate(objs):
        flat: dict[str, Any] = {}
        _flatten_value(o, "", flat)
        for k, x in flat.items():
            if isinstance(x, str):
                text.setdefault(k, x)
                continue
            col = cols.get(k)
            if col is None:
                col = cols[k] = np.full(n, np.nan)
                have[k] = np.zeros(n, dtype=bool)
            if x is not None:
                col[i] = x
                have[k][i] = True
    missing = {k: ~h for k, h in have.items() if not h.all()}
    return cols, text, missing


def _split_path(path: str) -> list[Any]:
    keys: list[Any] = []
    for part in path.replace("]", "").split("."):
        bits = part.split("[")
        keys.append(bits[0])
        keys.extend(int(b) for b in bits[1:])
    return keys


def _columnise_dicts(objs: Sequence[dict], first: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, str],
                                                                          dict[str, np.ndarray]] | None:
    """Column-wise extraction when every message has the first message's fields (None otherwise)."""
    cols: dict[str, np.ndarray] = {}
    text: dict[str, str] = {}
    missing: dict[str, np.ndarray] = {}
    try:
        for path, x0 in first.items():
            level: Any = objs
            for k in _split_path(path):
                level = [o[k] for o in level]
            if isinstance(x0, str):
                text[path] = x0
                continue
            if None in level:
                miss = np.fromiter((x is None for x in level), dtype=bool, count=len(level))
                arr = np.array([np.nan if x is None else x for x in level], dtype=np.float64)
                missing[path] = miss
            else:
                arr = np.array(level, dtype=np.float64)
            if arr.ndim != 1:
                return None
            cols[path] = arr
    except (KeyError, IndexError, TypeError, ValueError, OverflowError):
        return None
    # a later message with *more* fields would be missed: check the key count of the top level
    if len(set(map(len, objs))) != 1:
        return None
    return cols, text, missing


# --------------------------------------------------------------------------- decoding
def _decode_cdr_fixed(col: _Collected, schema: Any, where: str) -> tuple[dict[str, np.ndarray], dict[str, str], tuple | None] | None:
    """Columns of fixed-layout CDR messages via a structured dtype (None if the layout is not fixed)."""
    from ._cdr import NotFixed, build_layout, header_stamp_fields, parse_msgdef

    if not col.rows or schema is None or schema.encoding != "ros2msg":
        return None
    first = col.rows[0][0].tobytes()
    try:
        types = parse_msgdef(schema.name, schema.data.decode("utf-8"))
        main = next(iter(types))
        dt, numeric, checks, strings = build_layout(types, main, first)
    except (NotFixed, UnicodeDecodeError, StopIteration):
        return None
    ref = np.frombuffer(first, dtype=dt)[0]
    n = sum(part.shape[0] for part in col.rows)
    cols = {p: np.empty(n, dtype=np.float64) for p in numeric}
    # chunk by chunk (~1 MB each): the strided field reads stay in cache, unlike one pass
    # per field over the whole topic
    a = 0
    for part in col.rows:
        rec = np.ascontiguousarray(part).view(dt).ravel()
        for c in checks:
            if not np.all(rec[c] == ref[c]):
                return None  # a string or sequence of another length: the layout does not hold
        if not np.all(part[:, :2] == part[0, :2]):
            return None  # mixed encapsulation
        b = a + rec.size
        for p in numeric:
            cols[p][a:b] = rec[p]
        a = b
    text = {}
    for s in strings:
        text[s] = ref[s].rstrip(b"\0").decode("utf-8", "replace") if s in dt.names else ""
    stamp = header_stamp_fields(types, main)
    return cols, text, stamp


def _generic_decoder(schema: Any, channel: Any, where: str) -> Any:
    enc = channel.message_encoding
    if enc in ("cdr", "protobuf"):
        if enc == "cdr":
            mod = lazy_import("mcap_ros2.decoder", "ros2", where, "ROS 2 CDR messages that are not of a fixed layout")
        else:
            mod = lazy_import("mcap_protobuf.decoder", "protobuf", where, "protobuf MCAP messages")
        try:
            with stdout_to_stderr():  # mcap_ros2's msgdef parser prints its complaints
                fn = mod.DecoderFactory().decoder_for(enc, schema)
        except Exception as e:  # the decoders raise their own errors on a schema they cannot parse
            raise ReaderError(f"{where}: topic {channel.topic!r}: cannot parse its {getattr(schema, 'encoding', '')} "
                              f"schema {getattr(schema, 'name', '')!r} ({type(e).__name__}: {e})") from None
    elif enc == "json":
        fn = _json_loads()
    else:
        fn = None
    return fn


def _channel_columns(col: _Collected, schema: Any, channel: Any,
                     where: str) -> tuple[dict[str, np.ndarray], dict[str, str], str, dict[str, np.ndarray]]:
    """Decode one channel: columns by field path, text fields, the path used, and masks of missing entries."""
    enc = channel.message_encoding
    if enc == "json":
        data = b"[" + b",".join(p for p in col.json_parts if p) + b"]"
        # hundreds of thousands of small dicts trigger the cyclic GC over and over (they hold
        # no cycles): pausing it halves the time of a large topic
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            objs = _json_loads()(data)
            if not isinstance(objs, list):  # pragma: no cover - the brackets make it a list
                raise ValueError("not a list")
            cols, text, missing = _columnise(objs)
        except (ValueError, RecursionError, TypeError, OverflowError) as e:
            # orjson's JSONDecodeError is a ValueError; a deeply nested payload a RecursionError
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise ReaderError(f"{where}: topic {channel.topic!r} holds invalid JSON ({msg})") from None
        finally:
            if was_enabled:
                gc.enable()
        return cols, text, "columnar-json", missing
    if enc == "cdr":
        fixed = _decode_cdr_fixed(col, schema, where)
        if fixed is not None:
            return fixed[0], fixed[1], "columnar-cdr", {}
    fn = _generic_decoder(schema, channel, where)
    if fn is None:
        warnings.warn(f"{where}: topic {channel.topic!r}: message encoding {enc!r} not supported; skipped",
                      DataQualityWarning, stacklevel=4)
        return {}, {}, "skipped", {}
    blobs = col.to_blobs()
    try:
        objs = [fn(b) for b in blobs]
    except Exception as e:  # a decoder's own error on a corrupt payload
        raise ReaderError(f"{where}: topic {channel.topic!r}: cannot decode a {enc} message ({e})") from None
    try:
        cols, text, missing = _columnise(objs)
    except (ValueError, TypeError, OverflowError, RecursionError) as e:
        raise ReaderError(f"{where}: topic {channel.topic!r}: a {enc} message holds an unusable value "
                          f"({type(e).__name__}: {e})") from None
    return cols, text, f"decoded-{enc}", missing
