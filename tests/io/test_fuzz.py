"""The mutation fuzzer over every reader, at a CI size (benchmarks/fuzz_readers.py runs the long one)."""

from __future__ import annotations

import numpy as np
import pytest

from . import fuzzing

#: cases per CI run: about a thousand over all seeds (60 per seed file)
CI_CASES = 60 * len(fuzzing.SEEDS)


@pytest.fixture(scope="module")
def seed_dir(tmp_path_factory):
    pytest.importorskip("pyulog")
    pytest.importorskip("pymavlink")
    d = tmp_path_factory.mktemp("fuzz-seeds")
    fuzzing.make_seeds(d)
    return d


def test_seeds_are_valid_flights(seed_dir):
    """Every seed reads as a valid flight (so mutations start from real structure)."""
    for name, (fname, _family) in fuzzing.SEEDS.items():
        res = fuzzing.run_case(seed_dir / fname)
        assert res["outcome"] == "valid", (name, res)


def test_mutations_are_seeded_and_bounded(seed_dir, tmp_path):
    """The same case seed gives the same bytes and options; different seeds give different files."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a, oa = fuzzing.case_input(seed_dir, "mcap-ros2", 12345, tmp_path / "a")
    b, ob = fuzzing.case_input(seed_dir, "mcap-ros2", 12345, tmp_path / "b")
    assert a.read_bytes() == b.read_bytes() and oa == ob
    seen = set()
    src = (seed_dir / fuzzing.SEEDS["csv"][0]).read_bytes()
    for cs in range(20):
        m = fuzzing.mutate(src, "text", np.random.default_rng(cs))
        # at most three edits, each growing the file by at most three 401-byte numbers
        assert 0 < len(m) < len(src) + 4000
        seen.add(m)
    assert len(seen) >= 18


def test_fuzz_every_reader(seed_dir):
    """A few hundred mutated files: each read is a FdtoolError or a flight with sound time bases.

    Any other exception, a hang over 10 s, a crash or a peak RSS over 1 GiB fails
    the test, naming the cases to replay with ``benchmarks/fuzz_readers.py --replay``.
    """
    cases = fuzzing.plan(fuzzing.SEEDS, CI_CASES, seed=20261218)
    results = fuzzing.run_cases(seed_dir, cases, jobs=2)
    assert len(results) == CI_CASES
    summary = fuzzing.summarise(results)
    failures = [f"{f.replay} {f.kind}: {f.message}" for s in summary.values() for f in s.failures]
    assert not failures, "\n".join(failures)
    unclear = [f"{u.replay} {u.kind}: {u.message}" for s in summary.values() for u in s.unclear]
    assert not unclear, "errors that are not one line naming the file:\n" + "\n".join(unclear)
    for name, s in summary.items():
        assert s.cases == s.errors + s.valid, name
        assert s.max_seconds < fuzzing.TIME_LIMIT and s.max_rss < fuzzing.MEMORY_LIMIT, name
    # the mutations reach past the first checks: some cases of the text and log formats still read
    assert all(summary[k].valid > 0 for k in ("csv", "ulog", "dataflash", "ascii", "mat"))


def test_worker_reports_a_failure_it_is_shown(seed_dir, tmp_path, monkeypatch):
    """The harness can fail: an exception that is not a FdtoolError is classified as a failure."""
    import fdtool.io

    def boom(*a, **k):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(fdtool.io, "read", boom)
    res = fuzzing.run_case(seed_dir / fuzzing.SEEDS["csv"][0])
    assert res["outcome"] == "failure" and res["kind"] == "ZeroDivisionError"
