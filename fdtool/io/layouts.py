"""Column layouts of legacy flight-data matrices (SIDPAC ``fdata``, F-18 HARV, DLR ATTAS, HFB-320).

Legacy analyses (SIDPAC, FVSysID) keep a flight as one numeric matrix, a column per
signal, with the meaning of each column fixed by convention rather than written in
the file.  A layout gives each column the name and unit the convention uses, so a
reader can turn the matrix into named channels (``layout="attas"``) and an aircraft
config can map them by name (``[channels.q] source = "QRGY"``) or by column number
(``[channels.q] column = 8``).

Names are the sources' own labels (ATTAS ``QRGY``, SIDPAC ``airspeed``), not
canonical names: the labels say what was measured where (ATTAS ``ALCG`` is measured
at the nose boom despite its name), and the mapping decides what becomes ``alpha``.
Column numbers are 1-based, as the documentation of every one of these layouts writes
them.  Columns a layout does not name are read as ``col<k>``.

Sources: the channel lists of ``../shared/flight-data/README.md`` (SIDPAC's ``varlab``
labels, SIDPAC's ``harv2sid`` mapping, Jategaonkar 2015's data descriptions).
"""

from __future__ import annotations

from typing import Mapping

from ..errors import ReaderError

#: layout name -> {1-based column: (name, unit)}
LAYOUTS: dict[str, Mapping[int, tuple[str, str]]] = {
    # SIDPAC standard fdata (Klein & Morelli 2006; the Twin Otter and F-16 example files)
    "sidpac": {
        1: ("time", "s"), 2: ("airspeed", "ft/s"), 3: ("beta", "deg"), 4: ("alpha", "deg"),
        5: ("p", "deg/s"), 6: ("q", "deg/s"), 7: ("r", "deg/s"),
        8: ("phi", "deg"), 9: ("theta", "deg"), 10: ("psi", "deg"),
        11: ("ax", "g"), 12: ("ay", "g"), 13: ("az", "g"),
        14: ("elevator", "deg"), 15: ("aileron", "deg"), 16: ("rudder", "deg"),
        17: ("te_flap", "deg"), 18: ("le_flap", "deg"),
        27: ("qbar", "psf"), 28: ("mach", "1"), 29: ("rho", "slug/ft^3"), 30: ("altitude", "ft"),
        31: ("lon_stick", "in"), 32: ("lat_stick", "in"), 33: ("rud_pedal", "in"), 34: ("throttle", "deg"),
        38: ("thrust_left", "lbf"), 39: ("thrust_right", "lbf"),
        42: ("pdot", "deg/s^2"), 43: ("qdot", "deg/s^2"), 44: ("rdot", "deg/s^2"),
        45: ("x_cg", "in"), 46: ("y_cg", "in"), 47: ("z_cg", "in"),
        48: ("mass", "slug"), 49: ("Ixx", "slug*ft^2"), 50: ("Iyy", "slug*ft^2"), 51: ("Izz", "slug*ft^2"),
        52: ("Ixz", "slug*ft^2"),
        53: ("ax_meas", "g"), 54: ("ay_meas", "g"), 55: ("az_meas", "g"),
        56: ("alpha_dot", "deg/s"), 57: ("beta_dot", "deg/s"),
        61: ("CX", "1"), 62: ("CY", "1"), 63: ("CZ", "1"), 64: ("Cl", "1"), 65: ("Cm", "1"), 66: ("Cn", "1"),
        67: ("CD", "1"), 68: ("CYw", "1"), 69: ("CL", "1"), 70: ("CT", "1"),
        71: ("phat", "1"), 72: ("qhat", "1"), 73: ("rhat", "1"),
        74: ("u", "ft/s"), 75: ("v", "ft/s"), 76: ("w", "ft/s"),
        77: ("sarea", "ft^2"), 78: ("bspan", "ft"), 79: ("cbar", "ft"),
    },
    # NASA F-18 HARV files (fdata_250h, fdata_342l, fdata_153b).  SIDPAC's harv2sid maps HARV
    # columns 1-10 and 14-24 onto the same SIDPAC columns, HARV 25-28 onto SIDPAC 28, 30, 27, 29.
    # Columns 11-13 hold ax, ay, az in g in all three files (az about -0.9 g); columns 48-50 are
    # g in the compatibility files but ft/s^2 in dcmp_lon_example, so they are left unnamed.
    "harv": {
        1: ("time", "s"), 2: ("airspeed", "ft/s"), 3: ("beta", "deg"), 4: ("alpha", "deg"),
        5: ("p", "deg/s"), 6: ("q", "deg/s"), 7: ("r", "deg/s"),
        8: ("phi", "deg"), 9: ("theta", "deg"), 10: ("psi", "deg"),
        11: ("ax", "g"), 12: ("ay", "g"), 13: ("az", "g"),
        14: ("elevator", "deg"), 15: ("aileron", "deg"), 16: ("rudder", "deg"),
        25: ("mach", "1"), 26: ("altitude", "ft"), 27: ("qbar", "psf"),
    },
    # DLR ATTAS (VFW-614), the 45-channel files of Jategaonkar (2015): fAttas*.mat and the qst
    # ASCII files.  HQNH is ft and PSTAT hPa in the .mat files (m and Pa in the qst header,
    # which an ASCII read takes from the header instead).
    "attas": {
        1: ("T", "s"), 2: ("AXCG", "m/s^2"), 3: ("AYCG", "m/s^2"), 4: ("AZCG", "m/s^2"),
        5: ("AYCKP", "m/s^2"), 6: ("AZCKP", "m/s^2"),
        7: ("PRGX", "deg/s"), 8: ("QRGY", "deg/s"), 9: ("RRGZ", "deg/s"),
        10: ("PHI", "deg"), 11: ("THE", "deg"), 12: ("PSI", "deg"),
        13: ("ALCG", "deg"), 14: ("BECG", "deg"), 15: ("VTASCG", "m/s"), 16: ("HQNH", "ft"),
        17: ("PDOT", "deg/s^2"), 18: ("QDOT", "deg/s^2"), 19: ("RDOT", "deg/s^2"),
        20: ("HRADIO", "m"), 21: ("VCAS", "m/s"), 22: ("DELV", "deg"), 23: ("IHTRM", "deg"),
        24: ("N1T1L", "%"), 25: ("N1T2R", "%"), 26: ("DLC_L", "deg"), 27: ("DLC_R", "deg"),
        28: ("DAIL_L", "deg"), 29: ("DAIL_R", "deg"), 30: ("DRUD", "deg"),
        31: ("MACH", "1"), 32: ("SAT", "K"), 33: ("PSTAT", "hPa"), 34: ("RHO", "kg/m^3"),
        35: ("PHLAT", "deg"), 36: ("LALON", "deg"), 37: ("FN_L", "N"), 38: ("FN_R", "N"),
        39: ("FUELUS", "kg"), 40: ("BETDOT", "deg/s"), 41: ("FW", "1"), 42: ("ALDOT", "deg/s"),
        43: ("FLAP", "deg"), 44: ("DSPL_L", "deg"), 45: ("DSPL_R", "deg"),
    },
    # HFB-320 Hansa Jet (hfb320_1_10*.asc; SI and radians throughout)
    "hfb320": {
        1: ("T", "s"), 2: ("DELV", "rad"), 3: ("PDYN", "Pa"), 4: ("THRUST", "N"), 5: ("TASCG", "m/s"),
        6: ("ALFCG", "rad"), 7: ("THE", "rad"), 8: ("Q", "rad/s"), 9: ("QDOT", "rad/s^2"),
        10: ("AXCG", "m/s^2"), 11: ("AZCG", "m/s^2"), 12: ("AYCG", "m/s^2"), 13: ("P", "rad/s"),
        14: ("R", "rad/s"), 15: ("PDOT", "rad/s^2"), 16: ("RDOT", "rad/s^2"), 17: ("BETCG", "rad"),
        18: ("PHI", "rad"), 19: ("DAIL", "rad"), 20: ("DRUD", "rad"),
    },
    # Jategaonkar's simulated lateral motion with turbulence (y13aus_da1.asc): measured signals,
    # then the noise-free simulated ones ("_true"), process and measurement noise.
    "y13aus": {
        1: ("T", "s"), 2: ("PDOT", "rad/s^2"), 3: ("RDOT", "rad/s^2"), 4: ("AY", "m/s^2"),
        5: ("P", "rad/s"), 6: ("R", "rad/s"), 7: ("DA", "rad"), 8: ("DR", "rad"), 9: ("VK", "m/s"),
        10: ("P_STATE", "rad/s"), 11: ("R_STATE", "rad/s"),
        12: ("PDOT_true", "rad/s^2"), 13: ("RDOT_true", "rad/s^2"), 14: ("AY_true", "m/s^2"),
        15: ("P_true", "rad/s"), 16: ("R_true", "rad/s"), 17: ("DA_true", "rad"), 18: ("DR_true", "rad"),
        19: ("VK_true", "m/s"), 20: ("P_STATE_true", "rad/s"), 21: ("R_STATE_true", "rad/s"),
        22: ("process_noise_1", "1"), 23: ("process_noise_2", "1"),
        24: ("noise_PDOT", "rad/s^2"), 25: ("noise_RDOT", "rad/s^2"), 26: ("noise_AY", "m/s^2"),
        27: ("noise_P", "rad/s"), 28: ("noise_R", "rad/s"),
    },
}


def column_names(n_columns: int, layout: str | None, where: str) -> tuple[list[str], list[str]]:
    """Names and units of the ``n_columns`` columns of a matrix under ``layout``.

    Parameters
    ----------
    n_columns : int
        Columns of the matrix.
    layout : str or None
        A key of :data:`LAYOUTS`, or None (every column ``col<k>``, no unit).
    where : str
        File name for the error message.

    Returns
    -------
    (list of str, list of str)
        Names and units, one per column.

    Raises
    ------
    ReaderError
        Unknown layout, or a layout naming columns the matrix does not have.
    """
    names = [f"col{k}" for k in range(1, n_columns + 1)]
    units = [""] * n_columns
    if layout is None:
        return names, units
    if layout not in LAYOUTS:
        raise ReaderError(f"{where}: unknown layout {layout!r} (known: {', '.join(sorted(LAYOUTS))})")
    spec = LAYOUTS[layout]
    last = max(spec)
    # a layout may describe more columns than a file of it holds (SIDPAC files hold 58-90):
    # name what is there, but a matrix narrower than the layout's core signals is not of it
    core = max(k for k in spec if k <= 16) if any(k <= 16 for k in spec) else last
    if n_columns < core:
        raise ReaderError(f"{where}: layout {layout!r} needs at least {core} columns, the matrix has {n_columns}")
    for k, (name, unit) in spec.items():
        if k <= n_columns:
            names[k - 1], units[k - 1] = name, unit
    return names, units


__all__ = ["LAYOUTS", "column_names"]
