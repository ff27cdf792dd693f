"""MCAP reader: ROS 2 CDR and JSON fast paths, fallbacks, time sources, optional encodings."""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np
import pytest

from fdtool import DataQualityWarning, ReaderError
from fdtool.io import read
from fdtool.io.mcap import IMU_MSGDEF

from . import makers


def _check_imu(f, truth, time_source="header"):
    t_ns = truth["t_ns"] + (truth["stamp_offset_ns"] if time_source == "header" else 0)
    g = f["/imu/data/angular_velocity.y"]
    np.testing.assert_array_equal(g.values, truth["gyro"][:, 1])
    np.testing.assert_array_equal(f["/imu/data/linear_acceleration.z"].values, truth["acc"][:, 2])
    np.testing.assert_array_equal(f["/imu/data/orientation.w"].values, truth["quat"][:, 3])
    assert g.unit == "rad/s" and f["/imu/data/linear_acceleration.z"].unit == "m/s^2"
    t0 = min(int(t_ns[0]), int(truth["tj_ns"][0]))
    np.testing.assert_allclose(g.time, (t_ns - t0) * 1e-9, atol=1e-12)
    np.testing.assert_array_equal(f["/air/V"].values, truth["air"]["V"])
    assert f.meta["start_time_ns"] == t0


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_ros2_imu_fast_path(tmp_path, compression):
    path, truth = makers.make_ros2_mcap(tmp_path / "imu.mcap", compression=compression)
    f = read(path)
    _check_imu(f, truth)
    topics = f.meta["mcap"]["topics"]
    assert topics["/imu/data"]["decode"] == "columnar-cdr"
    assert topics["/air"]["decode"] == "columnar-json"
    assert topics["/imu/data"]["text"]["header.frame_id"] == "base_link"
    assert f.meta["mcap"]["read_path"] == "index"
    # the other clock is kept: log time = header stamp - offset
    lt = f["/imu/data/log_time"]
    np.testing.assert_allclose(lt.time - lt.values, truth["stamp_offset_ns"] * 1e-9, atol=1e-12)
    # covariance arrays are expanded by index
    assert "/imu/data/orientation_covariance[8]" in f


def test_time_source_log(tmp_path):
    path, truth = makers.make_ros2_mcap(tmp_path / "imu.mcap")
    f = read(path, time_source="log")
    _check_imu(f, truth, time_source="log")
    hs = f["/imu/data/header.stamp"]
    np.testing.assert_allclose(hs.values - hs.time, truth["stamp_offset_ns"] * 1e-9, atol=1e-12)
    assert f["/imu/data/angular_velocity.x"].meta["time_source"] == "log"
    with pytest.raises(ReaderError, match="time_source"):
        read(path, time_source="gps")


def test_fast_path_equals_library_reader(tmp_path):
    path, _ = makers.make_ros2_mcap(tmp_path / "imu.mcap", n=400)
    fast, slow = read(path), read(path, fast=False)
    assert slow.meta["mcap"]["read_path"] == "library"
    assert fast.names == slow.names
    for c in fast:
        np.testing.assert_array_equal(c.time, slow[c.name].time)
        np.testing.assert_array_equal(c.values, slow[c.name].values)


def test_matches_mcap_ros2_decoder(tmp_path):
    """The structured-dtype view gives what mcap_ros2 decodes, value for value."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, _ = makers.make_ros2_mcap(tmp_path / "imu.mcap", n=120)
    with open(path, "rb") as fh:
        msgs = [m for _, ch, _, m in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/imu/data"])]
    f = read(path)
    np.testing.assert_array_equal(f["/imu/data/angular_velocity.z"].values, [m.angular_velocity.z for m in msgs])
    np.testing.assert_array_equal(f["/imu/data/angular_velocity_covariance[4]"].values,
                                  [m.angular_velocity_covariance[4] for m in msgs])


def _imu_msg(i, frame_id):
    return {"header": {"stamp": {"sec": 1000 + i // 100, "nanosec": (i % 100) * 10_000_000}, "frame_id": frame_id},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}, "orientation_covariance": [0.0] * 9,
            "angular_velocity": {"x": float(i), "y": 2.0 * i, "z": -1.0}, "angular_velocity_covariance": [0.0] * 9,
            "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 9.81}, "linear_acceleration_covariance": [0.0] * 9}


def test_variable_layout_falls_back_to_decoder(tmp_path):
    """frame_id lengths differ between messages: no fixed layout, decoded message by message."""
    from mcap_ros2.writer import Writer

    path = tmp_path / "var.mcap"
    with open(path, "wb") as fh, Writer(fh) as w:
        schema = w.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF)
        for i in range(50):
            w.write_message("/imu", schema, _imu_msg(i, "a" * (1 + i % 3)), log_time=1000 * 10**9 + i * 10**7,
                            publish_time=10**9 + i * 10**7)
    f = read(path)
    assert f.meta["mcap"]["topics"]["/imu"]["decode"] == "decoded-cdr"
    np.testing.assert_array_equal(f["/imu/angular_velocity.y"].values, 2.0 * np.arange(50))
    np.testing.assert_allclose(np.diff(f["/imu/angular_velocity.y"].time), 0.01, atol=1e-12)


def _json_file(path, index_types=None, use_chunking=True):
    from mcap.writer import Writer

    kw = {} if index_types is None else {"index_types": index_types}
    with open(path, "wb") as fh:
        w = Writer(fh, use_chunking=use_chunking, chunk_size=2000, **kw)
        w.start()
        sid = w.register_schema("s", "jsonschema", b"{}")
        cid = w.register_channel("/j", "json", sid)
        for i in range(200):
            w.add_message(cid, log_time=i * 5_000_000, publish_time=0, data=json.dumps(
                {"a": i, "b": {"c": [i * 0.5, -i]}, "name": "x"}).encode())
        w.finish()
    return path


@pytest.mark.parametrize("variant", ["full", "chunk-index-only", "no-index", "unchunked"])
def test_json_index_variants(tmp_path, variant):
    from mcap.writer import IndexType

    kw = {"full": {}, "chunk-index-only": {"index_types": IndexType.CHUNK},
          "no-index": {"index_types": IndexType.NONE}, "unchunked": {"use_chunking": False}}[variant]
    f = read(_json_file(tmp_path / "j.mcap", **kw))
    np.testing.assert_array_equal(f["/j/a"].values, np.arange(200))
    np.testing.assert_array_equal(f["/j/b.c[1]"].values, -np.arange(200))
    np.testing.assert_allclose(f["/j/b.c[0]"].time, np.arange(200) * 0.005, atol=1e-12)
    assert f.meta["mcap"]["topics"]["/j"]["text"] == {"name": "x"}
    expected = {"full": "index", "chunk-index-only": "index+scan", "no-index": "library", "unchunked": "library"}
    assert f.meta["mcap"]["read_path"] == expected[variant]


def test_topics_filter(tmp_path):
    path, _ = makers.make_ros2_mcap(tmp_path / "imu.mcap")
    f = read(path, topics=["/air"])
    assert all(n.startswith("/air/") for n in f.names)
    with pytest.raises(ReaderError, match="no numeric channels"):
        read(path, topics=["/nope"])


def test_unsupported_encoding_warns(tmp_path):
    from mcap.writer import Writer

    path = tmp_path / "enc.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("s", "jsonschema", b"{}")
        cj = w.register_channel("/j", "json", sid)
        cx = w.register_channel("/x", "cbor", 0)
        for i in range(5):
            w.add_message(cj, log_time=i * 10**6, publish_time=0, data=b'{"a": 1}')
            w.add_message(cx, log_time=i * 10**6, publish_time=0, data=b"\x01")
        w.finish()
    with pytest.warns(DataQualityWarning, match="'/x'.*'cbor' not supported"):
        f = read(path)
    assert f.names == ["/j/a"]


def test_json_fields_that_come_and_go(tmp_path):
    from mcap.writer import Writer

    path = tmp_path / "sparse.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        cid = w.register_channel("/s", "json", 0)
        for i in range(10):
            msg = {"a": i} if i % 2 else {"a": i, "b": None, "c": 10 * i}
            w.add_message(cid, log_time=i * 10**8, publish_time=0, data=json.dumps(msg).encode())
        w.finish()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = read(path)
    np.testing.assert_array_equal(f["/s/a"].values, np.arange(10))
    np.testing.assert_array_equal(f["/s/c"].values, [0, 20, 40, 60, 80])
    np.testing.assert_allclose(f["/s/c"].time, [0, 0.2, 0.4, 0.6, 0.8])
    assert "/s/b" not in f  # null everywhere: no samples


def _pb_imu_class():
    """A protobuf message type built at run time: Imu {Timestamp timestamp; Vec3 gyro; repeated double v}."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

    pool = descriptor_pool.DescriptorPool()
    ts = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(ts)
    pool.Add(ts)
    fdp = descriptor_pb2.FileDescriptorProto(name="fdtest.proto", package="fdtest",
                                             dependency=["google/protobuf/timestamp.proto"], syntax="proto3")
    vec = fdp.message_type.add(name="Vec3")
    for i, n in enumerate("xyz"):
        vec.field.add(name=n, number=i + 1, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE)
    imu = fdp.message_type.add(name="Imu")
    imu.field.add(name="timestamp", number=1, type=descriptor_pb2.FieldDescriptorProto.TYPE_MESSAGE,
                  type_name=".google.protobuf.Timestamp")
    imu.field.add(name="gyro", number=2, type=descriptor_pb2.FieldDescriptorProto.TYPE_MESSAGE, type_name=".fdtest.Vec3")
    imu.field.add(name="v", number=3, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE,
                  label=descriptor_pb2.FieldDescriptorProto.LABEL_REPEATED)
    pool.Add(fdp)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName("fdtest.Imu"))


def test_protobuf_messages(tmp_path):
    pytest.importorskip("mcap_protobuf")
    from mcap_protobuf.writer import Writer

    Imu = _pb_imu_class()
    path = tmp_path / "pb.mcap"
    with open(path, "wb") as fh, Writer(fh) as w:
        for i in range(30):
            m = Imu()
            m.timestamp.seconds = 100 + i // 10
            m.timestamp.nanos = (i % 10) * 100_000_000 + 5_000
            m.gyro.x, m.gyro.y, m.gyro.z = 0.1 * i, -0.2 * i, 1.0
            m.v.extend([float(i), 2.0 * i])
            t = 10**9 * 100 + i * 10**8
            w.write_message("/pb/imu", m, log_time=t, publish_time=t)
    f = read(path)
    assert f.meta["mcap"]["topics"]["/pb/imu"]["decode"] == "decoded-protobuf"
    np.testing.assert_allclose(f["/pb/imu/gyro.y"].values, -0.2 * np.arange(30))
    np.testing.assert_array_equal(f["/pb/imu/v[1]"].values, 2.0 * np.arange(30))
    # the message's own timestamp is the time base; the log time is kept
    assert f["/pb/imu/gyro.x"].meta["time_source"] == "header"
    np.testing.assert_allclose(f["/pb/imu/log_time"].time - f["/pb/imu/log_time"].values, 5e-6, atol=1e-9)


def test_protobuf_without_the_extra_names_it(tmp_path, monkeypatch):
    from mcap.writer import Writer

    path = tmp_path / "pb.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("pkg.Msg", "protobuf", b"\x00")
        cp = w.register_channel("/pb", "protobuf", sid)
        w.add_message(cp, log_time=1, publish_time=1, data=b"\x08\x01")
        w.finish()
    monkeypatch.setitem(sys.modules, "mcap_protobuf.decoder", None)  # as if the extra were not installed
    with pytest.raises(ReaderError, match=r"'protobuf' extra: pip install 'fdtool\[protobuf\]'"):
        read(path)


@pytest.mark.parametrize("offset_ns, expect", [(250_000, "header"), (3600 * 10**9, "log")])
def test_header_clock_far_from_log_time_is_not_used(tmp_path, offset_ns, expect):
    path, truth = makers.make_ros2_mcap(tmp_path / "imu.mcap", n=100, stamp_offset_ns=offset_ns)
    if expect == "log":
        with pytest.warns(DataQualityWarning, match="another clock"):
            f = read(path)
    else:
        f = read(path)
    assert f["/imu/data/angular_velocity.x"].meta["time_source"] == expect
    # either way the IMU and the JSON topic stay aligned (both start within 10 ms of t = 0)
    assert f["/imu/data/angular_velocity.x"].time[0] < 0.01 and f["/air/V"].time[0] < 0.01


def test_unset_header_stamps_fall_back_to_log_time(tmp_path):
    from mcap_ros2.writer import Writer

    path = tmp_path / "zero.mcap"
    with open(path, "wb") as fh, Writer(fh) as w:
        schema = w.register_msgdef("sensor_msgs/msg/Imu", IMU_MSGDEF)
        for i in range(20):
            m = _imu_msg(i, "imu")
            if i < 3:
                m["header"]["stamp"] = {"sec": 0, "nanosec": 0}
            w.write_message("/imu", schema, m, log_time=10**18 + i * 10**7, publish_time=0)
    with pytest.warns(DataQualityWarning, match="3 of 20 messages have no header stamp"):
        f = read(path)
    np.testing.assert_allclose(f["/imu/angular_velocity.x"].time, np.arange(20) * 0.01, atol=1e-12)
