"""Small-sample version of ``benchmarks/changes.py``: simulated failure flights, failure at a random time."""

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _study():
    spec = importlib.util.spec_from_file_location("changes_bench", REPO / "benchmarks" / "changes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_small_study():
    """Two seeds of every failure kind and three healthy flights of the same design (seeds 0-2,
    not chosen): the failures found in time and named in at least 8 of 10 flights, the
    post-change control power covered in at least 7 of the checked ones, no healthy flight
    with a change.  The 50-seed figures are in benchmarks/README.md."""
    study = _study()
    rows = [study.run_flight(kind, seed) for kind in study.KINDS for seed in (0, 1)]
    healthy = [study.run_flight("healthy", seed) for seed in (0, 1, 2)]
    s = study.summarise(rows + healthy)
    assert s["healthy"]["no_change"] == 1.0, [r["verdict"] for r in healthy]
    detected = sum(r["detected"] for r in rows)
    named = sum(r["named"] for r in rows)
    covered = [r["covered"] for r in rows if r["covered"] is not None]
    msg = "; ".join(f"{r['kind']}/{r['seed']}: {r['verdict'][:120]}" for r in rows)
    assert detected >= 8, msg
    assert named >= 8, msg
    assert len(covered) >= 6 and sum(covered) >= 0.7 * len(covered), msg
