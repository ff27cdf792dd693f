"""The covariance policy: one set of rules for the standard errors, degrees of freedom and quantiles
of every estimator (equation error, frequency domain, the recursive histories).

Each method computes two covariances of its estimates: the *conventional* one, which
assumes independent, equally scattered residuals (``s² (XᵀX)⁻¹``, or ``s² [Re(XᴴX)]⁻¹``
in the frequency domain), and the *coloured-residual corrected* one, a sandwich
``(XᵀX)⁻¹ Xᵀ Σ X (XᵀX)⁻¹`` with ``Σ`` the residuals' estimated autocovariance (time
domain, Morelli) or cross-spectral covariance (frequency domain).  What the tables
report from them is decided here, the same way for every method, under
``cov_type = "colored"`` (:func:`apply_policy`):

1. **Floor** (:data:`FLOOR_AT_CONVENTIONAL`): a corrected standard error is never
   reported below the *white* one, the conventional standard error of ``N``
   independent data.  The residual autocorrelation is itself estimated, noisily and,
   on short records, biased low (the residuals are orthogonal to the regressors); a
   corrected value below the white one says "whiter than white", which is sampling
   error.  The raw corrected values stay in the result
   (``EstimationResult.stderr_colored``).  In the time domain the samples are the
   data and the white standard error is the conventional one.  In the frequency
   domain the conventional formula counts every analysis frequency as an independent
   pair of equations, but ordinates closer than ``1/T`` are correlated: the data are
   ``N = Σ 2 m min(1, Δf T)`` independent equations (``m`` frequencies ``Δf`` apart
   over segments of length ``T``), and the white variance is the conventional one
   times ``n_eq / N`` (``white_scale``).  Without that, the floor would follow the
   frequency spacing, which is no property of the data.
2. **Effective samples**: parameter ``i`` has ``N_eff,i = N (σ_white,i / σ_i)²``
   independent samples (at most ``N``), the number that would give its corrected
   variance with white residuals.
3. **Small-sample factor**: the coloured analogue of ``s² = SSE / (N − n)``: each
   variance is multiplied by ``N_eff,i / (N_eff,i − n)``, ``n`` the number of
   estimated parameters (nuisance ones included).
4. **Degrees of freedom** of the Student t quantile (:func:`effective_dof`): the
   smaller of ``floor(min N_eff) − n`` and the fewest Satterthwaite degrees of freedom
   of the corrected variances of the derivatives (bias and boundary terms, trim
   quantities at zero frequency, do not count), at least 1.  A slowly varying
   regressor leans on a few low-frequency residual ordinates, so its corrected
   variance has far fewer degrees of freedom than ``N_eff`` suggests.
5. **Quantile** (:func:`t_quantile`): two-sided Student t with those degrees of
   freedom, normal when they are 0 or fewer.

``cov_type = "conventional"`` reports the conventional covariance with ``N − n``
degrees of freedom.  Both standard errors are always kept in the tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

#: cov_type values every estimator accepts
COV_TYPES = ("colored", "conventional")
#: rule 1: the corrected standard error is floored at the conventional one
FLOOR_AT_CONVENTIONAL = True


@dataclass(frozen=True)
class Covariance:
    """The covariance a table reports, with what it was made from.

    Attributes
    ----------
    cov : numpy.ndarray, shape (p, p)
        Covariance of the estimates the intervals use (units of the parameters squared).
    stderr : numpy.ndarray, shape (p,)
        ``sqrt(diag(cov))``.
    stderr_conventional : numpy.ndarray, shape (p,)
        Conventional standard errors (white residuals).
    stderr_colored : numpy.ndarray, shape (p,)
        Raw coloured-residual corrected standard errors (before the floor and the
        small-sample factor).
    n_effective : numpy.ndarray, shape (p,)
        Effective number of independent samples of each parameter (``N`` under
        ``cov_type = "conventional"``).
    dof : int
        Degrees of freedom of the intervals' Student t quantile.
    cov_type : str
        ``"colored"`` or ``"conventional"``.
    """

    cov: np.ndarray
    stderr: np.ndarray
    stderr_conventional: np.ndarray
    stderr_colored: np.ndarray
    n_effective: np.ndarray
    dof: int
    cov_type: str


def _se(cov: np.ndarray) -> np.ndarray:
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def effective_dof(n_effective: np.ndarray, n_params: int, satterthwaite: np.ndarray | None = None) -> int:
    """Rule 4: degrees of freedom of the t quantile, at least 1.

    Parameters
    ----------
    n_effective : numpy.ndarray
        Effective samples of the parameters (rule 2).
    n_params : int
        Parameters estimated (nuisance ones included).
    satterthwaite : numpy.ndarray, optional
        Satterthwaite degrees of freedom of the derivatives' corrected variances
        (non-finite entries ignored).
    """
    dof = int(max(1, np.floor(np.min(n_effective)) - n_params)) if np.size(n_effective) else 1
    if satterthwaite is not None:
        s = np.asarray(satterthwaite, dtype=float)
        s = s[np.isfinite(s)]
        if s.size:
            dof = int(max(1, min(dof, np.floor(np.min(s)))))
    return dof


def apply_policy(cov_colored: np.ndarray, cov_conventional: np.ndarray, n: float, n_params: int,
                 cov_type: str = "colored", satterthwaite: np.ndarray | None = None,
                 white_scale: float = 1.0) -> Covariance:
    """The covariance a table reports under ``cov_type`` (the module's rules 1-4).

    Parameters
    ----------
    cov_colored, cov_conventional : numpy.ndarray, shape (p, p)
        Coloured-residual corrected and conventional covariances of the ``p`` reported
        parameters.
    n : float
        Independent data (residual samples; in the frequency domain the independent real
        equations, rule 1).
    n_params : int
        Parameters estimated, nuisance ones included (``p`` or more).
    cov_type : {"colored", "conventional"}
        Which covariance the intervals use.
    satterthwaite : numpy.ndarray, optional
        Satterthwaite degrees of freedom of the corrected variances of the derivatives
        among the ``p`` (rule 4); None when the method has none.
    white_scale : float
        White variance over conventional variance (rule 1): 1 in the time domain,
        ``n_eq / n`` for a frequency grid finer than ``1/T``.

    Returns
    -------
    Covariance
    """
    cov_colored = np.asarray(cov_colored, dtype=float)
    cov_conventional = np.asarray(cov_conventional, dtype=float)
    se_col, se_conv = _se(cov_colored), _se(cov_conventional)
    if cov_type == "conventional":
        return Covariance(cov_conventional, se_conv, se_conv, se_col, np.full(se_conv.shape, float(n)),
                          int(max(np.floor(n) - n_params, 1)), "conventional")
    se_white = se_conv * np.sqrt(max(float(white_scale), 1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(se_col > 0, se_white / se_col, 1.0)
    if FLOOR_AT_CONVENTIONAL:
        k = np.maximum(k, 1.0)
    ratio = se_col * k / np.where(se_white > 0, se_white, 1.0)
    neff = np.minimum(n / np.maximum(ratio, 1.0) ** 2, float(n))
    k = k * np.sqrt(neff / np.maximum(neff - n_params, 1.0))
    cov = cov_colored * np.outer(k, k)
    return Covariance(cov, se_col * k, se_conv, se_col, neff, effective_dof(neff, n_params, satterthwaite), "colored")


def t_quantile(confidence: float, dof: int) -> float:
    """Rule 5: two-sided quantile of a ``confidence`` interval, Student t with ``dof`` (normal if ``dof`` ≤ 0).

    scipy.special's quantiles are the ones scipy.stats.t / norm call (bit-identical);
    importing scipy.stats would cost about 1 s on every run.
    """
    a = 0.5 * (1.0 + confidence)
    return float(special.stdtrit(dof, a)) if dof > 0 else float(special.ndtri(a))


__all__ = ["COV_TYPES", "Covariance", "FLOOR_AT_CONVENTIONAL", "apply_policy", "effective_dof", "t_quantile"]
