"""MCAP writers: a flight as JSON messages, and ROS 2 IMU files for tests and benchmarks.

One job: write MCAP files: :func:`write_mcap` (one JSON topic per channel-name
prefix, units and names in the channel metadata) and
:func:`write_ros2_imu_mcap` (``sensor_msgs/msg/Imu`` in CDR, as a ROS 2
recorder writes it).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import ReaderError
from ..flight import FlightData
from ._common import lazy_import

def _compression_types() -> dict[str, Any]:
    """The mcap library's chunk compressions by option name (imported lazily with the library)."""
    from mcap.writer import CompressionType

    return {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


def _register_number_schema(writer: Any, name: str, fields: Iterable[str]) -> int:
    """Register a ``jsonschema`` of an object whose ``fields`` are numbers; returns the schema id."""
    props = {fld: {"type": "number"} for fld in fields}
    return writer.register_schema(name=name, encoding="jsonschema",
                                  data=json.dumps({"type": "object", "properties": props}).encode())


def _topic_of(name: str) -> tuple[str, str]:
    """``"/imu/p"`` -> ``("/imu", "p")``; ``"q"`` -> ``("/fdtool", "q")``."""
    if "/" in name.strip("/"):
        topic, _, field = name.rstrip("/").rpartition("/")
        return (topic if topic.startswith("/") else "/" + topic), field
    return "/fdtool", name.strip("/")


def write_mcap(flight: FlightData, path: Path, compression: str = "zstd", chunk_size: int = 1 << 20) -> Path:
    """Write a flight as an MCAP file of JSON messages (atomically).

    Parameters
    ----------
    flight : FlightData
        The flight; each channel-name prefix before the last ``/`` is a topic.
    path : Path
        Output file.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Chunk size, bytes.

    Returns
    -------
    Path
        ``path``.  ``log_time`` = ``meta["start_time_ns"]`` (0 when unknown) plus
        the sample time; a message per distinct time of a topic with the fields
        sampled then; units (``units``) and original names (``fdtool_names``) as
        JSON in the channel metadata; the flight's scalar meta in a ``fdtool``
        metadata record.
    """
    from mcap.writer import Writer

    from .atomic import atomic_path

    comp = _compression_types().get(compression)
    if comp is None:
        raise ReaderError(f"{path}: unknown MCAP compression {compression!r} (zstd, lz4, none)")
    groups: dict[str, list[tuple[str, Any]]] = {}
    for c in flight:
        topic, field = _topic_of(c.name)
        if not field:
            raise ReaderError(f"{path}: channel name {c.name!r} has no field part")
        groups.setdefault(topic, []).append((field, c))
    base = int(flight.meta.get("start_time_ns") or 0)
    # messages of all topics, merged in time order so that chunks are time-ordered
    events: list[tuple[int, int, bytes]] = []
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        w = Writer(f, compression=comp, chunk_size=chunk_size)
        w.start(profile="", library="fdtool")
        cids: dict[str, int] = {}
        for topic, members in groups.items():
            sid = _register_number_schema(w, f"fdtool{topic.replace('/', '.')}", [fld for fld, _ in members])
            md = {"units": json.dumps({fld: c.unit for fld, c in members}),
                  "fdtool_names": json.dumps({fld: c.name for fld, c in members if c.name != f"{topic}/{fld}"})}
            cids[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid, metadata=md)
            keys = [np.round(c.time * 1e9).astype(np.int64) for _, c in members]
            grid = np.unique(np.concatenate(keys)) if keys else np.empty(0, np.int64)
            table = []
            for (fld, c), k in zip(members, keys):
                col = np.full(grid.size, np.nan)
                have = np.zeros(grid.size, bool)
                idx = np.searchsorted(grid, k)
                col[idx] = c.values
                have[idx] = True
                table.append((fld, col.tolist(), have))
            all_have = all(h.all() for _, _, h in table)
            for i, tk in enumerate(grid.tolist()):
                msg = {fld: (None if x != x else x) for fld, vals, h in table
                       for x in (vals[i],) if all_have or h[i]}
                events.append((base + tk, cids[topic], json.dumps(msg, allow_nan=False).encode()))
        events.sort(key=lambda e: e[0])
        seq: dict[int, int] = {}
        for t_ns, cid, data in events:
            s = seq.get(cid, 0)
            seq[cid] = s + 1
            w.add_message(cid, log_time=t_ns, publish_time=t_ns, data=data, sequence=s)
        scalar = {k: str(v) for k, v in flight.meta.items() if isinstance(v, (str, int, float, bool))}
        w.add_metadata("fdtool", scalar)
        w.finish()
    return Path(path)


IMU_MSGDEF = """std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""


def write_ros2_imu_mcap(
    path: str | Path,
    time_ns: np.ndarray,
    gyro: np.ndarray,
    accel: np.ndarray,
    quat_xyzw: np.ndarray | None = None,
    topic: str = "/imu/data",
    frame_id: str = "base_link",
    stamp_offset_ns: int = 0,
    json_topics: Mapping[str, tuple[np.ndarray, Mapping[str, np.ndarray]]] | None = None,
    compression: str = "zstd",
) -> Path:
    """Write a ROS 2 ``sensor_msgs/msg/Imu`` topic (CDR, via mcap_ros2) and optional JSON topics.

    For tests and the ingest benchmark: files as a ROS 2 recorder writes them.

    Parameters
    ----------
    path : str or Path
        Output file (written atomically).
    time_ns : numpy.ndarray
        Log times, int64 ns.
    gyro, accel : numpy.ndarray
        ``(n, 3)`` angular velocity (rad/s) and linear acceleration (m/s²), ROS FLU.
    quat_xyzw : numpy.ndarray, optional
        ``(n, 4)`` orientation; identity by default.
    topic, frame_id : str
        Topic and header frame.
    stamp_offset_ns : int
        Header stamp = log time + this (a sensor clock ahead of the recorder).
    json_topics : mapping, optional
        ``topic -> (time_ns, {field: values})`` written as JSON messages.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.

    Returns
    -------
    Path
        ``path``.
    """
    ros2w = lazy_import("mcap_ros2.writer", "ros2", path, "ROS 2 messages (writing)")
    from .atomic import atomic_path

    comp = _compression_types()[compression]
    time_ns = np.asarray(time_ns, dtype=np.int64)
    n = time_ns.size
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)) if quat_xyzw is None else np.asarray(quat_xyzw, dtype=float)
    events: list[tuple[int, int, Any]] = []  # (time, kind, payload) merged in time order
    for i in range(n):
        events.append((int(time_ns[i]), 0, i))
    json_topics = dict(json_topics or {})
    for k, (tt, _fields) in enumerate(json_topics.values()):
        tt = np.asarray(tt, dtype=np.int64)
        for i in range(tt.size):
            events.append((int(tt[i]), k + 1, i))
    events.sort(key=lambda e: (e[0], e[1]))
    zero9 = [0.0] * 9
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        w = ros2w.Writer(f, compression=comp)
        schema = w.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF)
        raw = w._writer  # the underlying mcap Writer: JSON channels go into the same file
        jcid = []
        cols = []
        for jt, (tt, fields) in json_topics.items():
            sid = _register_number_schema(raw, f"bench{jt.replace('/', '.')}", fields)
            jcid.append(raw.register_channel(topic=jt, message_encoding="json", schema_id=sid, metadata={}))
            cols.append({fld: np.asarray(v, dtype=float).tolist() for fld, v in fields.items()})
        g, a = np.asarray(gyro, dtype=float).tolist(), np.asarray(accel, dtype=float).tolist()
        ql = q.tolist()
        seqs = [0] * (len(jcid) + 1)
        for t, kind, i in events:
            if kind == 0:
                st = int(time_ns[i]) + int(stamp_offset_ns)
                msg = {"header": {"stamp": {"sec": st // 1_000_000_000, "nanosec": st % 1_000_000_000},
                                  "frame_id": frame_id},
                       "orientation": dict(zip("xyzw", ql[i])), "orientation_covariance": zero9,
                       "angular_velocity": dict(zip("xyz", g[i])), "angular_velocity_covariance": zero9,
                       "linear_acceleration": dict(zip("xyz", a[i])), "linear_acceleration_covariance": zero9}
                w.write_message(topic, schema, msg, log_time=t, publish_time=t, sequence=seqs[0])
                seqs[0] += 1
            else:
                c = cols[kind - 1]
                raw.add_message(jcid[kind - 1], log_time=t, publish_time=t, sequence=seqs[kind],
                                data=json.dumps({fld: v[i] for fld, v in c.items()}).encode())
                seqs[kind] += 1
        w.finish()
    return Path(path)
