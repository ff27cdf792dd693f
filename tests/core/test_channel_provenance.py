"""Provenance of frame-converted channels: each canonical component names the source field its values come from."""

import numpy as np
import pytest

from fdtool import Channel, FlightData, apply_mapping
from fdtool.channels import ChannelMap


def _flight(prefix: str, unit: str, values=(1.0, 2.0, 3.0)) -> FlightData:
    t = np.arange(4) * 0.1
    return FlightData([Channel(f"{prefix}.{c}", t, np.full(4, v), unit) for c, v in zip("xyz", values)])


@pytest.mark.parametrize("group,comps", [("position_ned", ("pos_n", "pos_e", "pos_d")),
                                         ("velocity_ned", ("vn", "ve", "vd"))])
def test_enu_components_name_the_field_they_come_from(group, comps):
    unit = "m" if group.startswith("position") else "m/s"
    f = _flight("/pose", unit)
    cmap = ChannelMap.from_dict({group: {"source": ["/pose.x", "/pose.y", "/pose.z"], "frame": "ENU"}})
    g = apply_mapping(f, cmap)
    north, east, down = (g[c] for c in comps)
    # ENU x is east, y is north, z is up
    assert (north.values[0], east.values[0], down.values[0]) == pytest.approx((2.0, 1.0, -3.0))
    assert (north.source, east.source, down.source) == ("/pose.y", "/pose.x", "/pose.z")
    assert (north.meta["sign"], east.meta["sign"], down.meta["sign"]) == (1, 1, -1)
    assert {c.meta["frame"] for c in (north, east, down)} == {"ENU"}


def test_flu_and_native_frames_keep_their_fields_and_record_the_sign():
    f = _flight("/imu/av", "rad/s")
    src = ["/imu/av.x", "/imu/av.y", "/imu/av.z"]
    flu = apply_mapping(f, ChannelMap.from_dict({"rates": {"source": src, "frame": "FLU"}}))
    assert [flu[c].source for c in ("p", "q", "r")] == src
    assert [flu[c].meta["sign"] for c in ("p", "q", "r")] == [1, -1, -1]
    frd = apply_mapping(f, ChannelMap.from_dict({"rates": {"source": src}}))
    assert [frd[c].source for c in ("p", "q", "r")] == src
    assert [frd[c].meta["sign"] for c in ("p", "q", "r")] == [1, 1, 1]
