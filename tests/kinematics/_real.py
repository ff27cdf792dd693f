"""FlightData from the SIDPAC example files (F-18 HARV and Twin Otter layouts) for the real-data tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdtool.flight import Channel, FlightData

DEG = np.pi / 180.0
FT = 0.3048
G = 9.80665

# canonical name -> (1-based column, factor to SI, SI unit)
HARV = {"V": (2, FT, "m/s"), "beta": (3, DEG, "rad"), "alpha": (4, DEG, "rad"),
        "p": (5, DEG, "rad/s"), "q": (6, DEG, "rad/s"), "r": (7, DEG, "rad/s"),
        "phi": (8, DEG, "rad"), "theta": (9, DEG, "rad"), "psi": (10, DEG, "rad"),
        "ax": (11, G, "m/s^2"), "ay": (12, G, "m/s^2"), "az": (13, G, "m/s^2"), "h": (26, FT, "m")}
# HARV columns 11-13 hold ax, ay, az in g in all three HARV files (az about -0.9 g); columns 48-50
# are g in the compat files but ft/s^2 in dcmp_lon_example, so 11-13 are used.
SIDPAC = dict(HARV, h=(30, FT, "m"))


def load(path: Path) -> FlightData:
    """The ``fdata*`` matrix of a SIDPAC example file as a canonical SI flight (time from 0)."""
    from scipy.io import loadmat

    d = loadmat(str(path))
    key = next(k for k in d if k.startswith("fdata"))
    fd = np.asarray(d[key], dtype=float)
    layout = HARV if key != "fdata" else SIDPAC
    t = fd[:, 0] - fd[0, 0]
    # the logged time steps jitter slightly; the records are uniformly sampled
    t = np.arange(t.size) * (t[-1] / (t.size - 1))
    chans = [Channel(n, t, fd[:, c - 1] * f, u, source=f"{key}[:, {c}]") for n, (c, f, u) in layout.items()]
    return FlightData(chans, {"flight_id": path.stem, "path": str(path)})


# SIDPAC's compat demos read the HARV accelerations from columns 48-50 (harv2sid maps them to
# its 11-13), in g in the compat files
HARV_SIDPAC = dict(HARV, ax=(48, G, "m/s^2"), ay=(49, G, "m/s^2"), az=(50, G, "m/s^2"))
HARV_SIDPAC.pop("h")


def load_sidpac_compat(path: Path) -> tuple[FlightData, np.ndarray, float]:
    """A SIDPAC compat example as SIDPAC's demo sees it: (flight, the ``fdata`` matrix, dt).

    The time base is uniform at the file's first interval, as SIDPAC integrates with
    ``dt = t(2) − t(1)`` (the lateral record's intervals jitter between 0.0249 and
    0.0251 s; SIDPAC takes 0.0249).
    """
    from scipy.io import loadmat

    d = loadmat(str(path))
    key = next(k for k in d if k.startswith("fdata"))
    fd = np.asarray(d[key], dtype=float)
    dt = float(fd[1, 0] - fd[0, 0])
    t = np.arange(fd.shape[0]) * dt
    chans = [Channel(n, t, fd[:, c - 1] * f, u, source=f"{key}[:, {c}]") for n, (c, f, u) in HARV_SIDPAC.items()]
    return FlightData(chans, {"flight_id": path.stem, "path": str(path)}), fd, dt
