"""Ingest benchmark: fdtool.read against the mcap library's own ``iter_decoded_messages``.

Writes a flight as MCAP into a temporary folder, a ROS 2 ``sensor_msgs/msg/Imu``
topic (CDR) at the base rate plus JSON topics at several rates, then measures in
one run, on the same file:

* ROS 2: ``iter_decoded_messages`` with ``mcap_ros2``'s decoder (collecting the
  gyro and accelerometer values) vs ``fdtool.read(path, topics=[imu])``;
* JSON: ``iter_decoded_messages`` with a JSON decoder factory (collecting every
  field) vs ``fdtool.read(path, topics=json_topics)``;

checks that both give identical values and prints messages per second and the
speed-up.  Default: one hour at 100 Hz (the issue's target case: >= 10x on ROS 2,
>= 3x on JSON).  Usage::

    python benchmarks/ingest.py                      # 3600 s at 100 Hz
    python benchmarks/ingest.py --duration-s 60 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

IMU_TOPIC = "/imu/data"
#: JSON topics: name -> (rate as a fraction of the base rate, fields)
JSON_TOPICS = {
    "/controls": (1.0, ("de", "da", "dr", "throttle")),
    "/air": (0.5, ("V", "alpha", "beta", "qbar")),
    "/gps": (0.1, ("lat", "lon", "alt", "vn", "ve", "vd")),
}


def make_file(path: Path, duration_s: float, rate_hz: float, seed: int = 1) -> dict[str, Any]:
    """Write the benchmark flight; returns message counts."""
    from fdtool.io.mcap import write_ros2_imu_mcap

    rng = np.random.default_rng(seed)
    t0 = 1_700_000_000_000_000_000
    n = int(round(duration_s * rate_hz))
    t_ns = t0 + np.round(np.arange(n) / rate_hz * 1e9).astype(np.int64)
    gyro = rng.normal(scale=0.1, size=(n, 3))
    acc = rng.normal(scale=0.5, size=(n, 3)) + [0.0, 0.0, 9.81]
    jt = {}
    for topic, (frac, fields) in JSON_TOPICS.items():
        r = rate_hz * frac
        m = int(round(duration_s * r))
        tt = t0 + 1_000_000 + np.round(np.arange(m) / r * 1e9).astype(np.int64)
        jt[topic] = (tt, {f: rng.normal(size=m) for f in fields})
    write_ros2_imu_mcap(path, t_ns, gyro, acc, topic=IMU_TOPIC, stamp_offset_ns=200_000, json_topics=jt)
    return {"imu": n, **{k: v[0].size for k, v in jt.items()}}


def _lib_ros2(path: Path) -> tuple[float, dict[str, list[float]], int]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    cols: dict[str, list[float]] = {k: [] for k in ("gx", "gy", "gz", "ax", "ay", "az")}
    t = time.perf_counter()
    n = 0
    with open(path, "rb") as f:
        for _s, _c, _m, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=[IMU_TOPIC]):
            w, a = msg.angular_velocity, msg.linear_acceleration
            cols["gx"].append(w.x)
            cols["gy"].append(w.y)
            cols["gz"].append(w.z)
            cols["ax"].append(a.x)
            cols["ay"].append(a.y)
            cols["az"].append(a.z)
            n += 1
    return time.perf_counter() - t, cols, n


def _lib_json(path: Path) -> tuple[float, dict[str, list[float]], int]:
    from mcap.decoder import DecoderFactory
    from mcap.reader import make_reader

    class JsonDecoderFactory(DecoderFactory):
        def decoder_for(self, message_encoding, schema):  # noqa: ANN001, ANN201 - the library's signature
            return json.loads if message_encoding == "json" else None

    cols: dict[str, list[float]] = {}
    t = time.perf_counter()
    n = 0
    with open(path, "rb") as f:
        for _s, ch, _m, msg in make_reader(f, decoder_factories=[JsonDecoderFactory()]).iter_decoded_messages(
                topics=list(JSON_TOPICS)):
            for k, v in msg.items():
                cols.setdefault(f"{ch.topic}/{k}", []).append(v)
            n += 1
    return time.perf_counter() - t, cols, n


def _fdtool(path: Path, topics: list[str]) -> tuple[float, Any]:
    import fdtool

    t = time.perf_counter()
    fl = fdtool.read(path, topics=topics)
    return time.perf_counter() - t, fl


def _best(fn: Any, repeat: int) -> Any:
    """Run ``fn`` ``repeat`` times; keep the fastest (first element of the result is the time)."""
    runs = [fn() for _ in range(max(1, repeat))]
    return min(runs, key=lambda r: r[0])


def run(duration_s: float = 3600.0, rate_hz: float = 100.0, out_dir: str | None = None,
        repeat: int = 1) -> dict[str, Any]:
    """Write the file, time both readers per encoding, check the values agree.

    ``repeat`` > 1 keeps the best of that many runs of each reader (the machine is shared:
    the minimum is the least disturbed measurement).

    Returns
    -------
    dict
        Sizes, times (s), throughputs (messages/s), speed-ups and ``identical`` flags.
    """
    with tempfile.TemporaryDirectory(dir=out_dir) as d:
        path = Path(d) / "ingest.mcap"
        t = time.perf_counter()
        counts = make_file(path, duration_s, rate_hz)
        t_write = time.perf_counter() - t
        size = path.stat().st_size

        lib_ros_s, lib_ros, n_ros = _best(lambda: _lib_ros2(path), repeat)
        fd_ros_s, fl = _best(lambda: _fdtool(path, [IMU_TOPIC]), repeat)
        names = {"gx": "angular_velocity.x", "gy": "angular_velocity.y", "gz": "angular_velocity.z",
                 "ax": "linear_acceleration.x", "ay": "linear_acceleration.y", "az": "linear_acceleration.z"}
        same_ros = all(np.array_equal(np.asarray(lib_ros[k]), fl[f"{IMU_TOPIC}/{v}"].values) for k, v in names.items())
        ros_path = fl.meta["mcap"]["topics"][IMU_TOPIC]["decode"]

        lib_js_s, lib_js, n_js = _best(lambda: _lib_json(path), repeat)
        fd_js_s, fj = _best(lambda: _fdtool(path, list(JSON_TOPICS)), repeat)
        same_js = set(lib_js) == set(fj.names) and all(
            np.array_equal(np.asarray(v, dtype=float), fj[k].values) for k, v in lib_js.items())

        fd_all_s, fa = _fdtool(path, None)  # type: ignore[arg-type]
    return {
        "duration_s": duration_s, "rate_hz": rate_hz, "repeat": repeat, "messages": counts, "file_bytes": size,
        "write_s": round(t_write, 2),
        "ros2": {"messages": n_ros, "mcap_iter_decoded_s": round(lib_ros_s, 3), "fdtool_read_s": round(fd_ros_s, 3),
                 "mcap_msgs_per_s": round(n_ros / lib_ros_s), "fdtool_msgs_per_s": round(n_ros / fd_ros_s),
                 "speedup": round(lib_ros_s / fd_ros_s, 1), "identical": bool(same_ros), "fdtool_path": ros_path},
        "json": {"messages": n_js, "mcap_iter_decoded_s": round(lib_js_s, 3), "fdtool_read_s": round(fd_js_s, 3),
                 "mcap_msgs_per_s": round(n_js / lib_js_s), "fdtool_msgs_per_s": round(n_js / fd_js_s),
                 "speedup": round(lib_js_s / fd_js_s, 1), "identical": bool(same_js)},
        "fdtool_read_all_s": round(fd_all_s, 3), "channels": len(fa),
    }


def main(argv: list[str] | None = None) -> int:
    """Command line: print the figures (``--json`` for one JSON object); exit 1 if values differ."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=3600.0, help="flight length, s (default 3600)")
    ap.add_argument("--rate-hz", type=float, default=100.0, help="IMU rate, Hz (default 100)")
    ap.add_argument("--out-dir", default=None, help="where the temporary file goes (default: system temp)")
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs per reader (default 1)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    r = run(a.duration_s, a.rate_hz, a.out_dir, a.repeat)
    if a.json:
        print(json.dumps(r))
    else:
        print(f"flight {r['duration_s']:g} s at {r['rate_hz']:g} Hz: {sum(r['messages'].values())} messages, "
              f"{r['file_bytes'] / 1e6:.1f} MB (written in {r['write_s']} s)")
        for enc in ("ros2", "json"):
            e = r[enc]
            print(f"{enc:5s} {e['messages']:>8d} msgs  mcap iter_decoded_messages {e['mcap_iter_decoded_s']:8.3f} s "
                  f"({e['mcap_msgs_per_s']:>9d} msg/s)  fdtool.read {e['fdtool_read_s']:7.3f} s "
                  f"({e['fdtool_msgs_per_s']:>9d} msg/s)  speed-up {e['speedup']:5.1f}x  identical={e['identical']}")
        print(f"fdtool.read of the whole file: {r['fdtool_read_all_s']} s, {r['channels']} channels")
    return 0 if (r["ros2"]["identical"] and r["json"]["identical"]) else 1


if __name__ == "__main__":
    sys.exit(main())
