"""Small log files written by the tests themselves, one maker per format.

Each maker returns the path and the truth it wrote (names -> (time s, values)),
so tests can check readers against known content.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from fdtool import Channel, FlightData
from fdtool.io import write

T0_NS = 1_700_000_000_000_000_000  # an epoch start, 2023-11-14


def sample_flight(n: int = 500, dt: float = 0.01, seed: int = 3) -> FlightData:
    """A canonical-named flight on one uniform time base."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    return FlightData(
        [
            Channel("q", t, 0.1 * np.sin(2 * np.pi * 0.5 * t) + 0.001 * rng.normal(size=n), "rad/s"),
            Channel("alpha", t, 3.0 + np.cos(t) + 0.01 * rng.normal(size=n), "deg"),
            Channel("V", t, 40.0 + 0.1 * rng.normal(size=n), "m/s"),
            Channel("de", t, np.where((t > 1) & (t < 2), 2.0, 0.0), "deg"),
        ],
        meta={"start_time_ns": T0_NS},
    )


def make_csv(path: Path) -> Path:
    return write(sample_flight(), path)


def make_parquet(path: Path) -> Path:
    return write(sample_flight(), path)


def make_json_mcap(path: Path, compression: str = "zstd", chunk_size: int = 1 << 20) -> Path:
    return write(sample_flight(), path, compression=compression, chunk_size=chunk_size)


def make_ros2_mcap(path: Path, n: int = 300, rate_hz: float = 100.0, stamp_offset_ns: int = 250_000,
                   compression: str = "zstd", json_rate_hz: float = 10.0) -> tuple[Path, dict]:
    """A ROS 2 Imu topic (CDR) plus a JSON topic; returns the path and the truth."""
    from fdtool.io.mcap import write_ros2_imu_mcap

    rng = np.random.default_rng(11)
    t_ns = T0_NS + np.round(np.arange(n) / rate_hz * 1e9).astype(np.int64)
    gyro = rng.normal(size=(n, 3))
    acc = rng.normal(size=(n, 3)) + [0, 0, 9.81]
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = int(n * json_rate_hz / rate_hz)
    tj = T0_NS + np.round(np.arange(m) / json_rate_hz * 1e9).astype(np.int64) + 3_000_000
    air = {"V": 30 + rng.normal(size=m), "alpha": rng.normal(size=m)}
    write_ros2_imu_mcap(path, t_ns, gyro, acc, q, topic="/imu/data", stamp_offset_ns=stamp_offset_ns,
                        json_topics={"/air": (tj, air)}, compression=compression)
    truth = {"t_ns": t_ns, "gyro": gyro, "acc": acc, "quat": q, "tj_ns": tj, "air": air,
             "stamp_offset_ns": stamp_offset_ns}
    return Path(path), truth


# --------------------------------------------------------------------------- PX4 ULog (by hand)
def _ulog_msg(msg_type: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), msg_type[0]) + payload


def make_ulog(path: Path, n_att: int = 200, n_air: int = 40, gps_utc_us: int | None = None,
              nan_rows: tuple[int, ...] = (), disorder: bool = False) -> tuple[Path, dict]:
    """A small ULog: header, flag bits, formats, a parameter, two subscriptions, data, a text message.

    ``nan_rows``: attitude rows whose ``rollspeed`` is logged as NaN; ``disorder``:
    attitude stamps 10 and 11 swapped (a decreasing timestamp in the log).

    Layout from the ULog specification (docs.px4.io "ULog File Format"):
    16-byte header (magic ``ULog`` 01 12 35, version, timestamp µs), then messages
    of ``uint16 size, uint8 type, payload``: B (flag bits), F (format), I (info),
    P (parameter), A (add logged message), D (data), L (logged string).
    """
    start_us = 1_000_000
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", start_us))
    # B: flag bits (compat 8, incompat 8, appended offsets 3 x u64)
    out += _ulog_msg(b"B", bytes(8) + bytes(8) + bytes(24))
    out += _ulog_msg(b"I", bytes([len(b"char[4] sys_name")]) + b"char[4] sys_name" + b"PX4 ")
    out += _ulog_msg(b"F", b"vehicle_attitude:uint64_t timestamp;float[4] q;float rollspeed;uint8_t[3] _padding0;")
    out += _ulog_msg(b"F", b"airspeed:uint64_t timestamp;float true_airspeed_m_s;float confidence;")
    out += _ulog_msg(b"F", b"vehicle_gps_position:uint64_t timestamp;uint64_t time_utc_usec;")
    key = b"float MPC_XY_VEL_MAX"
    out += _ulog_msg(b"P", bytes([len(key)]) + key + struct.pack("<f", 12.5))
    # A: multi_id u8, msg_id u16, name
    out += _ulog_msg(b"A", struct.pack("<BH", 0, 0) + b"vehicle_attitude")
    out += _ulog_msg(b"A", struct.pack("<BH", 0, 1) + b"airspeed")
    out += _ulog_msg(b"A", struct.pack("<BH", 1, 2) + b"airspeed")
    if gps_utc_us is not None:
        out += _ulog_msg(b"A", struct.pack("<BH", 0, 3) + b"vehicle_gps_position")
    rng = np.random.default_rng(5)
    t_att = start_us + 5000 + np.arange(n_att) * 4000          # 250 Hz
    t_air = start_us + 7000 + np.arange(n_air) * 25000         # 40 Hz
    q = rng.normal(size=(n_att, 4)).astype(np.float32)
    roll = rng.normal(size=n_att).astype(np.float32)
    roll[list(nan_rows)] = np.nan
    v = (20 + rng.normal(size=n_air)).astype(np.float32)
    v2 = (21 + rng.normal(size=n_air)).astype(np.float32)
    events = []
    for i in range(n_att):  # trailing padding of a format is not logged (ULog spec)
        events.append((int(t_att[i]), struct.pack("<H", 0) + struct.pack("<Q4ff", int(t_att[i]), *q[i], roll[i])))
    for i in range(n_air):
        events.append((int(t_air[i]), struct.pack("<H", 1) + struct.pack("<Qff", int(t_air[i]), v[i], 0.9)))
        events.append((int(t_air[i]) + 1, struct.pack("<H", 2) + struct.pack("<Qff", int(t_air[i]) + 1, v2[i], 0.8)))
    if gps_utc_us is not None:  # 5 Hz GPS; no UTC time (0) before the fix at the third sample
        for k in range(5):
            t = start_us + 100_000 + k * 200_000
            utc = 0 if k < 2 else gps_utc_us + (t - start_us)
            events.append((t, struct.pack("<H", 3) + struct.pack("<QQ", t, utc)))
    events.sort(key=lambda e: e[0])
    if disorder:  # two attitude messages written out of order
        att = [k for k, e in enumerate(events) if e[1][:2] == b"\0\0"]
        events[att[10]], events[att[11]] = events[att[11]], events[att[10]]
    for k, (t, payload) in enumerate(events):
        out += _ulog_msg(b"D", payload)
        if k == 10:
            out += _ulog_msg(b"L", struct.pack("<BQ", ord("6"), t) + b"takeoff detected")
    Path(path).write_bytes(bytes(out))
    truth = {"t_att_us": t_att, "q": q, "roll": roll, "t_air_us": t_air, "v": v, "v2": v2}
    return Path(path), truth


# --------------------------------------------------------------------------- ArduPilot DataFlash (by hand)
def _fmt_record(type_id: int, length: int, name: str, fmt: str, cols: str) -> bytes:
    return (b"\xa3\x95\x80" + struct.pack("<BB", type_id, length) + name.encode().ljust(4, b"\0")
            + fmt.encode().ljust(16, b"\0") + cols.encode().ljust(64, b"\0"))


def make_dataflash(path: Path, n: int = 300, junk: bool = True, variant: bool = False,
                   gps_week_ms: tuple[int, int] | None = None, nan_rows: tuple[int, ...] = (),
                   disorder: bool = False) -> tuple[Path, dict]:
    """A small DataFlash log: FMT records (FMT, UNIT, MULT, FMTU, IMU, ATT) and data.

    FMT records are 89 bytes: head ``A3 95 80``, type, length, name[4], format[16],
    columns[64].  IMU has an instance field ``I`` (two IMUs); ATT stores centidegrees
    (``c``, scaled by 0.01) to check format scaling; units come from FMTU.
    ``nan_rows``: rows whose IMU[0] ``GyrX`` and ATT ``Yaw`` are NaN; ``disorder``:
    the stamps of rows 10 and 11 swapped.
    """
    out = bytearray()
    out += _fmt_record(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    # UNIT: TimeUS Q, Id b, Label Z ; MULT: TimeUS Q, Id b, Mult d ; FMTU: TimeUS Q, FmtType B, UnitIds N, MultIds N
    out += _fmt_record(177, 3 + 8 + 1 + 64, "UNIT", "QbZ", "TimeUS,Id,Label")
    out += _fmt_record(178, 3 + 8 + 1 + 8, "MULT", "Qbd", "TimeUS,Id,Mult")
    out += _fmt_record(179, 3 + 8 + 1 + 16 + 16, "FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds")
    if variant:  # another firmware: a temperature field first, columns in another order
        out += _fmt_record(200, 3 + 8 + 4 + 1 + 6 * 4, "IMU", "QfBffffff", "TimeUS,T,I,AccX,AccY,AccZ,GyrX,GyrY,GyrZ")
    else:
        out += _fmt_record(200, 3 + 8 + 1 + 6 * 4, "IMU", "QBffffff", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    out += _fmt_record(201, 3 + 8 + 2 + 2 + 4, "ATT", "Qccf", "TimeUS,Roll,Pitch,Yaw")
    out += _fmt_record(202, 3 + 8 + 16 + 4, "PARM", "QNf", "TimeUS,Name,Value")
    out += _fmt_record(203, 3 + 8 + 64, "MSG", "QZ", "TimeUS,Message")
    out += _fmt_record(204, 3 + 8 + 1 + 4 + 2, "GPS", "QBIH", "TimeUS,Status,GMS,GWk")

    def rec(tid: int, payload: bytes) -> bytes:
        return b"\xa3\x95" + bytes([tid]) + payload

    for uid, label in ((ord("s"), "s"), (ord("E"), "rad/s"), (ord("o"), "m/s/s"), (ord("d"), "deg"),
                       (ord("-"), ""), (ord("#"), "instance")):
        out += rec(177, struct.pack("<Qb", 0, uid if uid < 128 else uid - 256) + label.encode().ljust(64, b"\0"))
    for mid, mult in ((ord("-"), 0.0), (ord("F"), 1e-6), (ord("0"), 1.0), (ord("?"), 1.0), (ord("B"), 0.01)):
        out += rec(178, struct.pack("<Qbd", 0, mid, mult))
    if variant:
        out += rec(179, struct.pack("<QB", 0, 200) + b"s-#oooEEE".ljust(16, b"\0") + b"F--??????".ljust(16, b"\0"))
    else:
        out += rec(179, struct.pack("<QB", 0, 200) + b"s#EEEooo".ljust(16, b"\0") + b"F-??????".ljust(16, b"\0"))
    out += rec(202, struct.pack("<Q", 1000) + b"ARSPD_FBW_MIN".ljust(16, b"\0") + struct.pack("<f", 9.0))
    out += rec(203, struct.pack("<Q", 1500) + b"ArduPlane V4.5.0".ljust(64, b"\0"))
    out += rec(179, struct.pack("<QB", 0, 201) + b"sddd".ljust(16, b"\0") + b"FBB?".ljust(16, b"\0"))
    rng = np.random.default_rng(9)
    t_us = 2_000_000 + np.arange(n) * 10_000
    gyro = rng.normal(size=(2, n, 3)).astype(np.float32)
    acc = rng.normal(size=(2, n, 3)).astype(np.float32)
    roll_cd = rng.integers(-9000, 9000, size=n).astype(np.int16)
    pitch_cd = rng.integers(-3000, 3000, size=n).astype(np.int16)
    yaw = rng.uniform(0, 360, size=n).astype(np.float32)
    gyro[0, list(nan_rows), 0] = np.nan
    yaw[list(nan_rows)] = np.nan
    if disorder:
        t_us[[10, 11]] = t_us[[11, 10]]
    for i in range(n):
        for inst in (0, 1):
            if variant:
                out += rec(200, struct.pack("<QfB6f", int(t_us[i]) + inst, 25.0, inst, *acc[inst, i], *gyro[inst, i]))
            else:
                out += rec(200, struct.pack("<QB6f", int(t_us[i]) + inst, inst, *gyro[inst, i], *acc[inst, i]))
        if i % 2 == 0:
            out += rec(201, struct.pack("<Qhhf", int(t_us[i]) + 5, roll_cd[i], pitch_cd[i], yaw[i]))
        if gps_week_ms is not None and i % 20 == 0:  # 5 Hz; 3-D fix (status 3) from the third sample
            wk, ms0 = gps_week_ms
            status = 3 if i >= 40 else 1
            ms = ms0 + (int(t_us[i]) - int(t_us[0])) // 1000
            out += rec(204, struct.pack("<QBIH", int(t_us[i]) + 7, status, ms if status == 3 else 0,
                                        wk if status == 3 else 0))
        if junk and i == n // 2:
            out += b"\x00\x11\x22"  # junk bytes: pymavlink prints 'bad header' for these
    Path(path).write_bytes(bytes(out))
    truth = {"t_us": t_us, "gyro": gyro, "acc": acc, "roll_deg": roll_cd * 0.01, "pitch_deg": pitch_cd * 0.01,
             "yaw": yaw}
    return Path(path), truth


# --------------------------------------------------------------------------- MCAP without summary, topic CSVs
def make_mcap_without_summary(path: Path, n: int = 60, compression: str = "zstd") -> Path:
    """A chunked JSON MCAP with no summary section (no index, no repeated records): read linearly.

    Two topics at different rates; ``header`` stamps on one of them so that the
    header-clock rule is exercised too.
    """
    import json

    from mcap.writer import CompressionType, IndexType, Writer

    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
    with open(path, "wb") as fh:
        w = Writer(fh, chunk_size=800, compression=comp, index_types=IndexType.NONE, repeat_channels=False,
                   repeat_schemas=False, use_statistics=False, use_summary_offsets=False)
        w.start(profile="", library="fdtool-tests")
        sid = w.register_schema("air", "jsonschema", b"{}")
        a = w.register_channel("/air", "json", sid, metadata={"units": json.dumps({"V": "m/s", "alpha": "rad"})})
        b = w.register_channel("/att", "json", sid)
        for i in range(n):
            t = T0_NS + i * 20_000_000
            w.add_message(a, log_time=t, publish_time=t, sequence=i,
                          data=json.dumps({"V": 30.0 + 0.1 * i, "alpha": 0.01 * i}).encode())
            if i % 2 == 0:
                st = t + 1_000_000
                w.add_message(b, log_time=t + 2_000_000, publish_time=t, sequence=i // 2, data=json.dumps(
                    {"header": {"stamp": {"sec": st // 10**9, "nanosec": st % 10**9}}, "phi": 0.001 * i}).encode())
        w.finish()
    return Path(path)


def make_topic_csvs(folder: Path, n: int = 30) -> list[Path]:
    """A folder of per-topic CSV files as ``rostopic echo -p`` writes them (``%time`` in epoch ns)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(21)
    out = []
    for topic, rate, fields in (("imu", 50.0, ("field.angular_velocity.x", "field.linear_acceleration.z")),
                                ("air", 10.0, ("field.measured",))):
        t = T0_NS + 7_000_000 + np.round(np.arange(n) / rate * 1e9).astype(np.int64)
        lines = ["%time," + ",".join(fields)]
        for i in range(n):
            lines.append(f"{t[i]}," + ",".join(repr(float(x)) for x in rng.normal(size=len(fields))))
        p = folder / f"flight-{topic}.csv"
        p.write_text("\n".join(lines) + "\n")
        out.append(p)
    return out


# --------------------------------------------------------------------------- decompression bombs
def zstd_rle_frame(total: int, declare_size: bool = True, prefix: bytes = b"") -> bytes:
    """A zstd frame of ``total`` bytes: ``prefix`` (a raw block), then zeros in RLE blocks.

    4 bytes per 128 KiB of zeros: 3 GiB in 96 KiB.  Frame layout from RFC 8878:
    magic, a frame header (single segment with an 8-byte content size, or a 2 MiB
    window without one), then blocks of a 3-byte header (last flag, type 0 = raw
    or 1 = RLE, size) and the raw bytes or the byte to repeat.
    """
    out = bytearray(b"\x28\xb5\x2f\xfd")
    out += (bytes([0xE0]) + struct.pack("<Q", total)) if declare_size else bytes([0x00, 0x58])
    bs = 1 << 17
    sizes = [bs] * ((total - len(prefix)) // bs)
    if (total - len(prefix)) % bs:
        sizes.append((total - len(prefix)) % bs)
    if prefix:
        out += ((0 if sizes else 1) | (len(prefix) << 3)).to_bytes(3, "little") + prefix
    for i, n in enumerate(sizes):
        out += ((1 if i == len(sizes) - 1 else 0) | (1 << 1) | (n << 3)).to_bytes(3, "little") + b"\x00"
    return bytes(out)


def lz4_zero_frame(total: int, declare_size: bool = True) -> bytes:
    """An lz4 frame of ``total`` zero bytes (a multiple of 4 MiB): one compressed 4 MiB block repeated.

    Independent blocks compress alike, so the frame is built without ever holding
    ``total`` bytes: lz4's best ratio on zeros is about 250:1.
    """
    import lz4.frame

    blk = 4 << 20
    c = lz4.frame.LZ4FrameCompressor(block_size=lz4.frame.BLOCKSIZE_MAX4MB, block_linked=False,
                                     content_checksum=False, auto_flush=True)
    head = c.begin(source_size=total if declare_size else 0)
    block = c.compress(bytes(blk))
    return head + block * (total // blk) + bytes(4)  # end mark: a zero block size


def make_mcap_bomb(path: Path, compression: str = "zstd", inflated: int = 3 << 30, declared: int | None = None,
                   summary: bool = True, chunks: int = 1, declare_frame_size: bool = True,
                   message: bool = False) -> Path:
    """An MCAP file whose chunk(s) inflate to ``inflated`` bytes each (a decompression bomb).

    Parameters
    ----------
    path : Path
        Output file.
    compression : {"zstd", "lz4"}
        Chunk compression.
    inflated : int
        Bytes each chunk's frame decompresses to.
    declared : int, optional
        Uncompressed size the chunk records declare (default: the truth).
    summary : bool
        Write a summary section with a chunk index per chunk (the fast path) or
        none (the linear library path).
    chunks : int
        Number of chunks.
    declare_frame_size : bool
        Whether the compressed frame states its own content size.
    message : bool
        zstd only: each chunk holds one well-formed message record whose payload
        is the zeros (so that its records parse and only the budget can stop it).
    """
    from mcap.data_stream import RecordBuilder
    from mcap.records import Channel as McapChannel
    from mcap.records import Chunk, ChunkIndex, DataEnd, Footer, Header, Schema

    head = struct.pack("<BQHIQQ", 0x05, inflated - 9, 1, 0, T0_NS, T0_NS) if message else b""
    frame = (zstd_rle_frame(inflated, declare_frame_size, head) if compression == "zstd"
             else lz4_zero_frame(inflated, declare_frame_size))
    b = RecordBuilder()
    b.write(b"\x89MCAP0\r\n")
    Header(profile="", library="fdtool-tests bomb").write(b)
    schema = Schema(id=1, name="air", encoding="jsonschema", data=b"{}")
    channel = McapChannel(id=1, topic="/air", message_encoding="json", schema_id=1, metadata={})
    schema.write(b)
    channel.write(b)
    index = []
    for k in range(chunks):
        at = b.count
        Chunk(compression=compression, data=frame, message_start_time=T0_NS, message_end_time=T0_NS + 10**9,
              uncompressed_crc=0, uncompressed_size=inflated if declared is None else declared).write(b)
        index.append(ChunkIndex(chunk_length=b.count - at, chunk_start_offset=at, compression=compression,
                                compressed_size=len(frame), message_end_time=T0_NS + 10**9, message_index_length=0,
                                message_index_offsets={}, message_start_time=T0_NS,
                                uncompressed_size=inflated if declared is None else declared))
    DataEnd(data_section_crc=0).write(b)
    start = 0
    if summary:
        start = b.count
        schema.write(b)
        channel.write(b)
        for ci in index:
            ci.write(b)
    Footer(summary_start=start, summary_offset_start=0, summary_crc=0).write(b)
    b.write(b"\x89MCAP0\r\n")
    Path(path).write_bytes(b.end())
    return Path(path)


def make_json_payload_mcap(path: Path, payloads: list[tuple[int, bytes]], topic: str = "/j") -> Path:
    """An MCAP file of one JSON topic holding ``payloads`` as given: ``(log time ns, raw JSON bytes)``.

    For payloads fdtool's writer cannot produce (``NaN`` tokens, nulls, messages out of order).
    """
    from mcap.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        cid = w.register_channel(topic, "json", w.register_schema("s", "jsonschema", b"{}"))
        for t, data in payloads:
            w.add_message(cid, log_time=int(t), publish_time=0, data=data)
        w.finish()
    return Path(path)
