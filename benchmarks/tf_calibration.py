"""Transfer-function fits on SIDPAC's examples: calibration of the Cramér–Rao σ over many noise draws (issue 19).

``fdoe_example.mat`` holds the noise-free pitch-rate response ``ytrue`` of the low-order
equivalent system (0.4 s + 0.1) e^{−0.2 s}/(s² + 0.9 s + 2) to a frequency sweep; SIDPAC's
``fdoe_demo`` adds 10 % (of its rms) white noise and fits.  Repeated here for many seeds:
the scatter of the estimates over the seeds against the σ the fit reports, the bias, and
the share within 2 σ of the truth.  Also reported: the fit of the file's own ``z`` and the
two fits of ``tfest_example.mat`` (first-order roll mode; roll and Dutch roll).

    python benchmarks/tf_calibration.py --seeds 100      # about a minute
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
import scipy.io as sio

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from fdtool.dynamics import build_model  # noqa: E402
from fdtool.estimation.output_error import Maneuver  # noqa: E402
from fdtool.estimation.transfer import FrequencyFitSettings, fit_frequency_output_error  # noqa: E402

DATA = REPO.parent / "shared" / "flight-data" / "sidpac"
LOES = {"kind": "transfer_function", "input": "stick", "output": "q", "numerator_order": 1, "denominator_order": 2,
        "delay": True, "parameters": {"b_1": 0.3, "b_0": 0.2, "a_1": 1.0, "a_0": 1.5, "tau": 0.1}}


def fit(model, t, u, z, freqs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fit_frequency_output_error(model, [Maneuver(t, u[:, None], z[:, None])],
                                          FrequencyFitSettings(frequencies_hz=tuple(freqs)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args(argv)
    d = sio.loadmat(str(DATA / "fdoe_example.mat"))
    t, u, yt, z, ptrue = (d[k].ravel() for k in ("t", "u", "ytrue", "z", "ptrue"))
    m = build_model("loes", LOES)
    freqs = np.arange(0.02, 1.0001, 0.02)  # fdoe_demo's band
    vals, ses = [], []
    for seed in range(args.seeds):
        zz = yt + 0.1 * np.sqrt(np.mean(yt ** 2)) * np.random.default_rng(seed).normal(size=yt.size)
        r = fit(m, t, u, zz, freqs)
        vals.append(r.table.values)
        ses.append(r.table.stderr)
    vals, ses = np.array(vals), np.array(ses)
    print(f"fdoe_example, the demo's data ({args.seeds} seeds of 10 % white noise on ytrue):")
    print(f"{'parameter':<10}{'truth':>8}{'mean':>10}{'sd':>9}{'mean se':>9}{'sd/se':>7}{'bias/sd':>8}{'<2se':>6}")
    inside = np.abs(vals - ptrue) < 2 * ses
    for i, n in enumerate(r.table.names):
        sd = vals[:, i].std(ddof=1)
        print(f"{n:<10}{ptrue[i]:>8.3g}{vals[:, i].mean():>10.4f}{sd:>9.4f}{ses[:, i].mean():>9.4f}"
              f"{sd / ses[:, i].mean():>7.2f}{(vals[:, i].mean() - ptrue[i]) / sd:>8.2f}{inside[:, i].mean():>6.0%}")
    r = fit(m, t, u, z, freqs)
    print("fdoe_example, the file's own z: " + ", ".join(
        f"{n} {v:.4g} ± {s:.2g} ({(v - p) / s:+.1f} σ)" for n, v, s, p in zip(r.table.names, r.table.values,
                                                                            r.table.stderr, ptrue)))
    d = sio.loadmat(str(DATA / "tfest_example.mat"))
    A, B, fd = d["A"], d["B"], d["fdata"]
    tt, uu, pp = fd[:, 0], fd[:, 14], np.radians(fd[:, 4])
    band = np.arange(0.1, 1.5001, 0.05)  # tfest_demo's band
    roll = build_model("roll", {"kind": "transfer_function", "input": "da", "output": "p", "numerator": ["L_da"],
                                "denominator": [1, "-L_p"], "parameters": {"L_da": -1.0, "L_p": -2.0}})
    r1 = fit(roll, tt, uu, pp, band)
    lam = np.linalg.eigvals(A)
    lam_roll = float(np.real(lam[np.argmin(np.abs(lam + 3.5))]))
    print(f"tfest_example, first-order roll mode: L_da {r1.table.value('L_da'):.4f} ± {r1.table.se('L_da'):.4f} "
          f"(B(2,1) {B[1, 0]:.4f}), L_p {r1.table.value('L_p'):.4f} ± {r1.table.se('L_p'):.4f} "
          f"(A(2,2) {A[1, 1]:.4f}, roll eigenvalue {lam_roll:.4f}), CIFER J {r1.extra['cifer'].cost:.1f}")
    m3 = build_model("p_da", {"kind": "transfer_function", "input": "da", "output": "p", "numerator_order": 2,
                              "denominator_order": 3, "parameters": {"b_2": -1.0, "b_0": -5.0, "a_2": 3.0,
                                                                     "a_1": 10.0, "a_0": 30.0}})
    r3 = fit(m3, tt, uu, pp, band)
    roots = np.roots(np.r_[1.0, r3.table.values[3:]])
    print(f"tfest_example, roll and Dutch roll (2/3): poles {np.round(roots, 3)}, CIFER J {r3.extra['cifer'].cost:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
