"""The planning study in small (benchmarks/planning.py --quick, 2 seeds): fly the plan, identify it with today's flight.

The 20-seed study is ``python benchmarks/planning.py --seeds 20`` (figures in
benchmarks/README.md); this runs its first two seeds with the quick settings (30 s
plans of 10 s and 20 s multisine periods, one rehearsal draw).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "planning.py"


def _study():  # noqa: ANN202
    spec = importlib.util.spec_from_file_location("planning_study", BENCH)
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_achieved_sigma_within_25_percent_of_predicted_and_the_plan_beats_doublets(tmp_path: Path) -> None:
    study = _study()
    runs = [study.run_seed(seed, quick=True, folder=tmp_path / str(seed)) for seed in (0, 1)]
    for x in runs:
        for t in study.TARGETS:
            for which in ("plan", "doublets"):
                ratio = x[which]["achieved"][t] / x[which]["predicted"][t]
                assert 0.75 <= ratio <= 1.25, f"seed {x['seed']} {which} {t}: achieved / predicted σ = {ratio:.3f}"
            # the plan beats the default doublets at least as long, predicted and flown
            assert x["plan"]["predicted"][t] < x["doublets"]["predicted"][t]
            assert x["plan"]["achieved"][t] < x["doublets"]["achieved"][t]
            # and the flights flown are improved on
            assert x["plan"]["achieved"][t] < x["today"][t]
    s = study.summarise(runs)
    assert s["seeds"] == 2 and all(s[f"beats:{t}"]["achieved"] == 2 for t in study.TARGETS)
