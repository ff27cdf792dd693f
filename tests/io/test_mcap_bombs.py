"""Decompression bombs: a one-line ReaderError before the memory is ever allocated, on every MCAP path.

Each bomb is read in a subprocess whose address space is limited to its size
after start-up plus 768 MiB (``RLIMIT_AS``), and its peak resident memory
during the read is measured (``VmHWM`` reset before each read): a reader that
inflated the 3 GiB chunk would fail with a MemoryError there instead of
taking the machine down, and the peak shows that nothing close was allocated.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from fdtool.io.mcap_records import CHUNK_CAP, MAX_RATIO, MIN_BUDGET, Budget, decompression_budget

from . import makers

GiB = 1 << 30

#: name -> (maker keywords, reader options, text the error must contain)
BOMBS = {
    "zstd-3GiB-summary": (dict(), {}, "declares 3221225472 bytes uncompressed"),
    "zstd-3GiB-no-summary": (dict(summary=False), {}, "declares 3221225472 bytes uncompressed"),
    "zstd-3GiB-library": (dict(), {"fast": False}, "declares 3221225472 bytes uncompressed"),
    "lz4-1.5GiB-summary": (dict(compression="lz4", inflated=3 * GiB // 2), {}, "declares 1610612736 bytes"),
    "lz4-1.5GiB-no-summary": (dict(compression="lz4", inflated=3 * GiB // 2, summary=False), {},
                              "declares 1610612736 bytes"),
    "zstd-frame-larger-than-chunk": (dict(declared=1 << 20), {}, "zstd frame of 3221225472 bytes in a chunk of"),
    "zstd-frame-larger-than-chunk-library": (dict(declared=1 << 20), {"fast": False}, "zstd frame of 3221225472"),
    "zstd-undeclared-frame": (dict(declared=1 << 20, declare_frame_size=False), {}, "corrupt MCAP chunk (zstd"),
    "lz4-undeclared-frame": (dict(compression="lz4", inflated=64 << 20, declared=1 << 20, declare_frame_size=False),
                             {}, "lz4 frame longer than the chunk's 1048576 bytes"),
    "budget-over-chunks": (dict(inflated=6 << 20, chunks=4, message=True), {}, "decompress to more than 16777216"),
    "budget-over-chunks-no-summary": (dict(inflated=6 << 20, chunks=4, message=True, summary=False), {},
                                      "decompress to more than 16777216"),
}

_READER = r"""
import json, resource, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from tests.io import fuzzing
cases = json.loads(sys.argv[2])
fuzzing.run_case(Path(cases[0][0]))  # warm up: imports, allocator arenas
with open("/proc/self/status") as f:
    vm = next(int(ln.split()[1]) * 1024 for ln in f if ln.startswith("VmSize:"))
resource.setrlimit(resource.RLIMIT_AS, (vm + (768 << 20), vm + (768 << 20)))
fuzzing._peak_rss_reset()
base = fuzzing._peak_rss()
for path, options in cases[1:]:
    res = fuzzing.run_case(Path(path), options)
    res["base_rss"] = base
    print(json.dumps(res), flush=True)
"""


@pytest.fixture(scope="module")
def bomb_results(tmp_path_factory, repo_dir):
    d = tmp_path_factory.mktemp("bombs")
    good = makers.make_json_mcap(d / "good.mcap")
    cases = [[str(good), {}]]
    for name, (kw, options, _) in BOMBS.items():
        cases.append([str(makers.make_mcap_bomb(d / f"{name}.mcap", **kw)), options])
    res = subprocess.run([sys.executable, "-c", _READER, str(repo_dir), json.dumps(cases)], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    lines = [json.loads(ln) for ln in res.stdout.splitlines() if ln.startswith("{")]
    assert len(lines) == len(BOMBS), res.stdout + res.stderr[-2000:]
    return {name: (line, d / f"{name}.mcap") for name, line in zip(BOMBS, lines)}


@pytest.mark.parametrize("name", list(BOMBS))
def test_bomb_is_a_one_line_error_in_bounded_memory(bomb_results, name):
    res, path = bomb_results[name]
    assert res["outcome"] == "error" and res["kind"] == "ReaderError", res
    assert BOMBS[name][2] in res["message"], res["message"]
    assert res["clear"], res["message"]  # one line, naming the file
    assert path.stat().st_size < 8 << 20  # the file is small; the chunk would be GiBs
    # the read allocated next to nothing: under 64 MiB above the warmed-up process
    assert res["rss"] - res["base_rss"] < 64 << 20, res
    assert res["seconds"] < 5.0, res


def test_budget_rule():
    assert decompression_budget(0) == MIN_BUDGET
    assert decompression_budget(106_000) == MIN_BUDGET  # the 106 KB bomb: 16 MiB, not 3 GiB
    assert decompression_budget(10 << 20) == MAX_RATIO * (10 << 20)
    assert decompression_budget(1 << 40) == 32 << 30  # the hard cap
    b = Budget("f.mcap", 1 << 20)
    b.charge(60 << 20, 100)
    with pytest.raises(Exception, match=r"f.mcap: MCAP chunks decompress to more than 104857600 bytes"):
        b.charge(50 << 20, 200)
    with pytest.raises(Exception, match="more than the 512 MiB a chunk may hold"):
        Budget("g.mcap", 1 << 30).charge(CHUNK_CAP + 1, 0)


def test_valid_files_read_the_same_through_the_bounded_paths(tmp_path):
    """The bounded inflater gives the same flight on zstd, lz4 and uncompressed chunks, fast or not."""
    import numpy as np

    from fdtool.io import read

    ref = None
    for comp in ("zstd", "lz4", "none"):
        p, _ = makers.make_ros2_mcap(tmp_path / f"r_{comp}.mcap", compression=comp)
        for fast in (True, False):
            f = read(p, fast=fast)
            if ref is None:
                ref = f
            assert f.names == ref.names
            for c in ref:
                np.testing.assert_array_equal(f[c.name].values, c.values)
                np.testing.assert_array_equal(f[c.name].time, c.time)
