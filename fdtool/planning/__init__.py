"""What to fly next: maneuver design from the identified model and its uncertainty (issue 23).

``plan(result_dirs, aircraft=..., targets=["Cn_r", "CY_beta"], sigma_goal="10%",
max_duration_s=60, criterion="D")`` designs the inputs (orthogonal multisines
shaped by a frequency-domain D- or A-optimal design, doublets, 3-2-1-1s, sweeps)
that minimise the predicted standard errors of the targets when the new maneuvers
are fitted together with the flights already flown (their information matrices
add), and says how many repeats reach the σ goal.  :func:`write_plan` writes the
plan as ``fdtool design-input`` CSV files and a one-page summary.  See
``docs/planning.md``.

Modules, one job each: :mod:`.information` (pure kernels: regressor responses,
information matrices, D/A criteria), :mod:`.optimal` (the frequency-domain design),
:mod:`.maneuvers` (flyable candidate records), :mod:`.current` (the results
flown), :mod:`.dynamics` (the identified model as a simulator), :mod:`.rehearsal`
(the best candidates flown in the simulator and identified with the flights flown,
which measures the coloured-residual correction and the ratings), :mod:`.settings`,
:mod:`.result`, :mod:`.planner` (:func:`plan`) and :mod:`.report` (files).
"""

from __future__ import annotations

from typing import Any

from .planner import parse_goal, plan
from .result import Candidate, Plan, Prediction
from .settings import PlanSettings

__all__ = ["Candidate", "Plan", "PlanSettings", "Prediction", "parse_goal", "plan", "write_plan"]


def __getattr__(name: str) -> Any:
    if name == "write_plan":  # the report imports jinja2 and matplotlib: only when writing
        from .report import write_plan

        return write_plan
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
