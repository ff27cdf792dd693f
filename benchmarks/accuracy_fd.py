"""Accuracy of the frequency-domain method on seed 000's F-4 longitudinal study (issue 6).

Linear F-4 at Mach 0.9 / 35 000 ft (states α, V or u, q, θ; input stabilator δ;
seed 000 eq. 33 with the Table 4 coefficients), two 2° stabilator doublets (0.5 s
half-width, at 1 s and 7 s) over 15 s sampled at 100 Hz; Gaussian noise on every
state, none on the control, σ_j = level·(max_j − min_j)/3 (seed 000 eq. 35).
The flights come from ``fdtool.sim`` (``--sim fdtool``, default: linear model,
zero-order-hold controls, so the inputs are transformed as held steps; SI units,
sensors at the CG) or from the test helper ``tests/estimation/test_frequency.py``
(``--sim helper``: scipy ``lsim`` with first-order hold, 0.1 s actuator ramps,
u in ft/s).  For each noise level 0/5/10/20 % and each of ``--seeds`` seeds the
α̇ and q̇ rows (regressors α, u, q, δ) are fitted at 0.1–2 Hz every 0.02 Hz, and
the script prints, beside seed 000 Table 5:

* fdtool's mean estimate and mean absolute error (MAE) over the seeds,
* the scatter (sample standard deviation) of the estimates across seeds,
* fdtool's mean standard error, coloured (the one the intervals use) and
  conventional, and their ratio to the scatter,
* the checks: MAE ≤ the seed's σ, and |σ_fdtool / scatter − 1| ≤ 30 %.

Two more tables give the coverage of the 95 % intervals (coloured and
conventional) with white and AR(1)-coloured equation error (``y = Xθ + e``, one
20 s record) and with three 3 s segments fitted together, over
``--calibration-seeds`` seeds; the coloured ones should cover 90–98 %.

The seed paper does not state its sample rate or the timing of its doublets;
they are chosen here as stated above.  Usage::

    python benchmarks/accuracy_fd.py                 # 50 seeds (about a minute)
    python benchmarks/accuracy_fd.py --seeds 200 --sim helper
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from scipy import signal  # noqa: E402

from fdtool.estimation.frequency import fit_frequency_domain  # noqa: E402
from tests.estimation.test_frequency import (  # noqa: E402
    F4_TRUTH, SEED_SIGMA, _coloured_problem, _short_segments_problem, fit_f4, simulate_f4,
)

PARAMS = ("Z_alpha", "M_alpha", "M_q", "M_de")
#: seed 000 Table 5 estimates at 0/5/10/20 % noise, and σ at 0 %.
SEED_ESTIMATE = {0.0: (-0.5341, -7.7414, -0.7135, -11.3337), 0.05: (-0.5286, -7.7527, -0.7063, -11.171),
                 0.10: (-0.5740, -7.7424, -0.6604, -11.2016), 0.20: (-0.5057, -7.7707, -0.6835, -10.6869)}
SEED_SIGMA_ALL = {0.0: (7.46e-4, 0.0245, 8.0e-3, 0.0372), **SEED_SIGMA}


#: the same maneuver for fdtool.sim: two 2° doublets (0.5 s half-width) at 1 s and 7 s
SIM_INPUTS = "de:doublet@1,width=0.5,amp=2;de:doublet@7,width=0.5,amp=2"


def sample(seed: int, level: float, sim: str) -> tuple[np.ndarray, np.ndarray, float, str]:
    """States (α, u or V, q, θ), stabilator, dt and input hold of one noisy flight."""
    if sim == "helper":
        _, x, d = simulate_f4(seed, level)
        return x, d, 0.01, "smooth"
    from fdtool.sim import simulate_flight
    from fdtool.sim.sensors import SensorSpec

    # Linear F-4 about trim (seed 000 Table 4 coefficients, SI), 100 Hz; noise on the
    # four states only, sensors at the CG (no lever arms), as in the seed's study.
    spec = SensorSpec(noise_level=level, lever_arms=False, channels=("alpha", "V", "q", "theta"))
    r = simulate_flight("f4", SIM_INPUTS, 15.0, dt=0.01, fidelity="linear", noise=spec, seed=seed)
    fl = r.flight
    x = np.column_stack([fl.values(n) for n in ("alpha", "V", "q", "theta")])
    # fdtool.sim holds the controls between samples: transform them as held steps.
    return x, fl.values("de"), fl.dt, "zoh"


def run(level: float, seeds: int, sim: str) -> dict[str, np.ndarray]:
    """Estimates and standard errors of :data:`PARAMS` over ``seeds`` seeds at one noise level."""
    est, se, se_conv = [], [], []
    for seed in range(seeds):
        x, d, dt, hold = sample(seed, level, sim)
        ra, rq = fit_f4(x, d, dt=dt, input_hold=hold)
        rows = [(ra, "Z_alpha")] + [(rq, n) for n in PARAMS[1:]]
        est.append([r.table.value(n) for r, n in rows])
        se.append([r.table.se(n) for r, n in rows])
        se_conv.append([r.table.stderr_conventional[r.table.index(n)] for r, n in rows])
        if level == 0.0:
            break  # noise-free: every seed is the same flight
    return {"est": np.array(est), "se": np.array(se), "se_conv": np.array(se_conv)}


def calibration(seeds: int) -> bool:
    """Coverage of the 95 % intervals with coloured (AR(1)) equation error, ``y = Xθ + e``."""
    X, theta, f = _coloured_problem()
    ok = True
    print(f"Calibration: y = Xθ + AR(1) error, 20 s at 50 Hz, 0.1–2 Hz every 0.02 Hz, {seeds} seeds")
    print(f"{'rho':>5} {'param':<6} {'col/sc':>7} {'conv/sc':>8} {'cover col':>10} {'cover conv':>11}")
    for rho in (0.0, 0.9, 0.98):
        est, se, sec, cov, covc = [], [], [], [], []
        for seed in range(seeds):
            e = signal.lfilter([1.0], [1.0, -rho], np.random.default_rng(seed).standard_normal(X.shape[0])) * 2e-3
            r = fit_frequency_domain(X, X @ theta + e, 0.02, f, ["a", "q", "u"], emit_warnings=False)
            ci = r.table.conf_int()
            t_c = r.table.t_quantile * r.table.stderr_conventional
            est.append(r.table.values)
            se.append(r.table.stderr)
            sec.append(r.table.stderr_conventional)
            cov.append((ci[:, 0] <= theta) & (theta <= ci[:, 1]))
            covc.append(np.abs(r.table.values - theta) <= t_c)
        sc = np.std(est, axis=0, ddof=1)
        for i, name in enumerate(("a", "q", "u")):
            c = float(np.mean(np.array(cov)[:, i]))
            ok &= 0.90 <= c <= 0.98
            r_col, r_conv = np.mean(se, axis=0)[i] / sc[i], np.mean(sec, axis=0)[i] / sc[i]
            print(f"{rho:>5.2f} {name:<6} {r_col:>7.2f} {r_conv:>8.2f} "
                  f"{c:>10.1%} {np.mean(np.array(covc)[:, i]):>11.1%}")
    print()
    Xs, theta, f = _short_segments_problem()
    print(f"Short segments: three 3 s doublets at 50 Hz fitted together, white error, {seeds} seeds")
    est, se, sec, cov, covc = [], [], [], [], []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        ys = [X @ theta + 0.01 * rng.standard_normal(X.shape[0]) for X in Xs]
        r = fit_frequency_domain(Xs, ys, 0.02, f, ["a", "q", "u"], emit_warnings=False)
        ci = r.table.conf_int()
        est.append(r.table.values)
        se.append(r.table.stderr)
        sec.append(r.table.stderr_conventional)
        cov.append((ci[:, 0] <= theta) & (theta <= ci[:, 1]))
        covc.append(np.abs(r.table.values - theta) <= r.table.t_quantile * r.table.stderr_conventional)
    sc = np.std(est, axis=0, ddof=1)
    for i, name in enumerate(("a", "q", "u")):
        c = float(np.mean(np.array(cov)[:, i]))
        ok &= 0.90 <= c <= 0.98
        print(f"{'':>5} {name:<6} {np.mean(se, axis=0)[i] / sc[i]:>7.2f} {np.mean(sec, axis=0)[i] / sc[i]:>8.2f} "
              f"{c:>10.1%} {np.mean(np.array(covc)[:, i]):>11.1%}   (dof {r.table.dof})")
    print()
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--calibration-seeds", type=int, default=200)
    ap.add_argument("--sim", choices=("fdtool", "helper"), default="fdtool",
                    help="fdtool.sim's linear F-4 (default) or the test helper (scipy, first-order hold)")
    args = ap.parse_args(argv)
    truth = np.array([F4_TRUTH[p] for p in PARAMS])
    if args.sim == "fdtool":
        from fdtool.sim import simulate_flight

        dim = simulate_flight("f4", SIM_INPUTS, 1.0, dt=0.01, fidelity="linear").truth["dimensional"]
        truth = np.array([dim[p] for p in PARAMS])
    ok = True
    print(f"F-4 frequency-domain accuracy, {args.seeds} seeds per noise level, simulator: {args.sim} "
          f"(seed 000 Table 5 beside)\n")
    head = (f"{'noise':>5} {'param':<8} {'truth':>9} {'seed est':>9} {'seed σ':>8} | {'fd mean':>9} {'MAE':>8} "
            f"{'scatter':>8} {'σ col':>8} {'σ conv':>8} {'col/sc':>6} {'conv/sc':>7}  checks")
    print(head)
    print("-" * len(head))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for level in (0.0, 0.05, 0.10, 0.20):
            r = run(level, args.seeds, args.sim)
            est, se, sec = r["est"], r["se"], r["se_conv"]
            mae = np.mean(np.abs(est - truth), axis=0)
            sc = est.std(axis=0, ddof=1) if est.shape[0] > 1 else np.full(4, np.nan)
            for i, p in enumerate(PARAMS):
                s_sig = SEED_SIGMA_ALL[level][i]
                c1 = mae[i] <= s_sig
                ratio = se[:, i].mean() / sc[i]
                ratio_c = sec[:, i].mean() / sc[i]
                checks = f"MAE≤σseed {'ok' if c1 else 'FAIL'}"
                if level > 0:
                    c2 = abs(ratio - 1) <= 0.3
                    checks += f", σ≈scatter {'ok' if c2 else 'FAIL'}"
                    ok &= c1 and c2
                print(f"{level:>5.0%} {p:<8} {truth[i]:>9.4f} {SEED_ESTIMATE[level][i]:>9.4f} {s_sig:>8.3g} | "
                      f"{est[:, i].mean():>9.4f} {mae[i]:>8.3g} {sc[i]:>8.3g} {se[:, i].mean():>8.3g} "
                      f"{sec[:, i].mean():>8.3g} {ratio:>6.2f} {ratio_c:>7.2f}  {checks}")
            print()
        ok &= calibration(args.calibration_seeds)
    print("all checks hold" if ok else "SOME CHECKS FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
