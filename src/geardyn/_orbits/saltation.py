"""Saltation matrices of state- and time-dependent switching surfaces (private).

A trajectory of ``x' = f_-(x, t)`` reaches the switching surface ``h(x, t) = 0`` at
``(x_s, t_s)`` and continues as ``x' = f_+(x, t)`` from ``x_s^+ = g(x_s)`` (``g`` the
identity unless the switch is an impact). A perturbation ``dx`` just before the switch
becomes ``S dx`` just after it, with the saltation matrix

    S = G + (f_+ - G f_-) n^T / (n^T f_- + dh/dt),     G = dg/dx,  n = dh/dx,

all evaluated at the switch (Aizerman & Gantmakher 1958; M\\"uller 1995; Leine & Nijmeijer,
*Dynamics and Bifurcations of Non-Smooth Mechanical Systems*, Springer 2004, section 7.2).
The denominator is the rate of ``h`` along the incoming flow: it vanishes at a grazing
contact, where no saltation matrix exists. Entry into a Filippov sliding mode is the case
``f_+`` = the sliding vector field; at an exit from it ``f_+ = f_-`` and ``S = I``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError

__all__ = ["saltation_matrix", "GRAZING_TOL"]

#: ``|n^T f_- + dh/dt|`` below this fraction of ``|n| |f_-| + |dh/dt|`` counts as grazing
GRAZING_TOL = 1e-12


def saltation_matrix(
    f_minus: ArrayLike,
    f_plus: ArrayLike,
    normal: ArrayLike,
    dh_dt: float = 0.0,
    jump: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The saltation matrix of one switch (see the module docstring).

    Parameters
    ----------
    f_minus, f_plus : array (n,)
        The vector fields before and after the switch at the switching point (state units
        per second).
    normal : array (n,)
        Gradient ``dh/dx`` of the indicator function at the switching point.
    dh_dt : float
        Explicit time derivative ``dh/dt`` of the indicator (1/s times its units): nonzero
        for a moving surface such as ``V_kin,i(t) - w_i(t) delta' = 0``.
    jump : array (n, n), optional
        Jacobian ``dg/dx`` of the state jump at the switch (an impact law); identity if
        None.

    Returns
    -------
    ndarray (n, n)

    Raises
    ------
    ParameterError
        For inconsistent shapes, non-finite input, or a grazing switch (the incoming flow
        tangent to the surface), where no saltation matrix exists.
    """
    fm = np.asarray(f_minus, dtype=float)
    fp = np.asarray(f_plus, dtype=float)
    nv = np.asarray(normal, dtype=float)
    if fm.ndim != 1 or fp.shape != fm.shape or nv.shape != fm.shape:
        shapes = (fm.shape, fp.shape, nv.shape)
        raise ParameterError("saltation_matrix(f_minus, f_plus, normal)", shapes,
                             "three vectors of one length n")  # fmt: skip
    n = fm.size
    g = np.eye(n) if jump is None else np.asarray(jump, dtype=float)
    if g.shape != (n, n):
        raise ParameterError("saltation_matrix(jump)", g.shape, f"an ({n}, {n}) matrix")
    dh_dt = float(dh_dt)
    if not (np.all(np.isfinite(fm)) and np.all(np.isfinite(fp)) and np.all(np.isfinite(nv))
            and np.all(np.isfinite(g)) and np.isfinite(dh_dt)):  # fmt: skip
        raise ParameterError("saltation_matrix", "non-finite input", "finite vectors")
    rate = float(nv @ fm) + dh_dt
    scale = float(np.linalg.norm(nv) * np.linalg.norm(fm)) + abs(dh_dt)
    if not abs(rate) > GRAZING_TOL * scale:
        raise ParameterError(
            "saltation_matrix(f_minus, normal, dh_dt)",
            rate,
            "a transversal crossing (n^T f_- + dh/dt != 0)",
            "the incoming flow grazes the switching surface",
        )
    return g + np.outer(fp - g @ fm, nv) / rate
