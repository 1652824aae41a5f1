"""The one Kalman covariance prediction, measurement update and Mahalanobis gate of the project.

All filters (CurviTrack, 12D LKF, 3D UKF, the heave predictor) correct their state with
:func:`gated_update`, which takes the innovation ``y``, its covariance ``S`` and the
state-measurement cross covariance ``C`` (``P H^T``; the UKF's measurements are linear in its
state, so its unscented cross covariance equals this one):

    d^2 = y^T S^-1 y            (gate: reject when d^2 > threshold)
    K   = C S^-1
    x  <- x + K y,   P <- P - K C^T

``P - C S^-1 C^T`` is symmetric up to rounding; it is not re-symmetrised (that costs a fifth of a
CurviTrack update) and the tests check that it stays symmetric to rounding over long runs.

Measurements of the linear filters select state components (``H`` is a row selection), so
:func:`selected_update` forms ``S = P[rows, rows] + R`` and ``C = P[:, rows]`` without building H.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from curvitrack.compiled import compiled
from curvitrack.geometry import wrap_to_pi

Array = NDArray[np.float64]


def gate_threshold(probability: float, dimension: int) -> float:
    """Chi-square quantile: squared Mahalanobis distance a valid measurement stays below."""
    return float(chi2.ppf(probability, dimension))


def covariance_time_update(P: Array, F: Array, Q: Array) -> Array:
    """Linear covariance prediction ``P <- F P F^T + Q``."""
    return F.dot(P).dot(F.T) + Q


def gated_update(
    x: Array, P: Array, y: Array, S: Array, C: Array, threshold: float
) -> tuple[Array, Array, float] | float:
    """Correct ``(x, P)`` with innovation ``y`` (covariance ``S``, cross covariance ``C``).

    Returns the new ``(x, P, d2)``, or only the squared Mahalanobis distance ``d2`` when it
    exceeds ``threshold`` (the state is then left as it was).
    """
    accepted, d2, x_new, P_new = _gated_update(x, P, y, S, C, threshold)
    return (x_new, P_new, d2) if accepted else d2


@compiled
def _cholesky_solve(S: Array, rhs: Array) -> Array | None:
    """``S^-1 rhs`` by a Cholesky factorisation of ``S`` (its lower triangle); None when ``S``
    is not positive definite."""
    m = len(S)
    L = np.zeros((m, m))
    for j in range(m):
        pivot = S[j, j]
        for k in range(j):
            pivot -= L[j, k] * L[j, k]
        if not pivot > 0.0:
            return None
        L[j, j] = math.sqrt(pivot)
        for i in range(j + 1, m):
            value = S[i, j]
            for k in range(j):
                value -= L[i, k] * L[j, k]
            L[i, j] = value / L[j, j]
    solved = np.empty_like(rhs)
    for c in range(rhs.shape[1]):  # L w = rhs, then L^T v = w
        for i in range(m):
            value = rhs[i, c]
            for k in range(i):
                value -= L[i, k] * solved[k, c]
            solved[i, c] = value / L[i, i]
        for i in range(m - 1, -1, -1):
            value = solved[i, c]
            for k in range(i + 1, m):
                value -= L[k, i] * solved[k, c]
            solved[i, c] = value / L[i, i]
    return solved


@compiled
def _gated_update(
    x: Array, P: Array, y: Array, S: Array, C: Array, threshold: float
) -> tuple[bool, float, Array, Array]:
    """:func:`gated_update`: (accepted, d2, new x, new P); x and P themselves when rejected.

    One Cholesky solve gives S^-1 y and S^-1 C^T together; the general solver (LU) is the
    fallback when S is not positive definite. A wild value gives d2 = inf (rejected)."""
    n, m = len(x), len(y)
    rhs = np.empty((m, 1 + n))
    rhs[:, 0] = y
    rhs[:, 1:] = C.T
    cholesky = _cholesky_solve(S, rhs)
    solved = np.linalg.solve(S, rhs) if cholesky is None else cholesky
    d2 = 0.0
    for i in range(m):
        d2 += y[i] * solved[i, 0]
    if not d2 <= threshold:  # also catches NaN
        return False, d2, x, P
    x_new, P_new = x.copy(), P.copy()
    for a in range(n):
        for i in range(m):
            x_new[a] += C[a, i] * solved[i, 0]
            for b in range(n):
                P_new[a, b] -= C[a, i] * solved[i, 1 + b]
    return True, d2, x_new, P_new


def selected_update(
    x: Array,
    P: Array,
    z: Array,
    rows: slice | NDArray[np.int_],
    R: Array,
    threshold: float,
    angle_index: int | None = None,
) -> tuple[Array, Array, float] | float:
    """Update with a measurement of the state components ``rows`` (H selects them).

    ``angle_index`` is the position within ``z`` of an angle [rad]: its innovation is wrapped to
    [-pi, pi) so that headings across +-pi do not jump.
    """
    y = z - x[rows]
    if angle_index is not None and not -math.pi <= y[angle_index] < math.pi:
        y[angle_index] = wrap_to_pi(y[angle_index])
    C = P[:, rows]
    S = C[rows] + R
    return gated_update(x, P, y, S, C, threshold)


@compiled
def constant_velocity_pose_covariance(
    P_pp: Array, P_pv: Array, P_vv: Array, Q_pp: Array, Q_vv: Array, step: float, steps: Array
) -> Array:
    """Pose covariance after ``k`` steps of a constant-velocity model, for every ``k`` in ``steps``
    (float64 (N,)).

    With ``A^k = [[I, k dt I], [0, I]]`` and per-step noise ``diag(Q_pp, Q_vv)`` the pose block is
    ``P_pp + T (P_pv + P_pv^T) + T^2 P_vv + k Q_pp + dt^2 (k-1) k (2k-1)/6 Q_vv`` with ``T = k dt``:
    the closed form of iterating ``P <- A P A^T + Q`` k times (a fractional k interpolates
    smoothly between steps). Returns shape (len(steps), n, n).
    """
    n = len(P_pp)
    out = np.empty((len(steps), n, n))
    for i in range(len(steps)):
        k = steps[i]
        T = k * step
        T2 = T * T
        growth = (step * step / 6.0) * (k - 1.0) * k * (2.0 * k - 1.0)
        for a in range(n):
            for b in range(n):
                out[i, a, b] = (
                    P_pp[a, b] + T * (P_pv[a, b] + P_pv[b, a]) + T2 * P_vv[a, b]
                    + k * Q_pp[a, b] + growth * Q_vv[a, b]
                )  # fmt: skip
    return out
