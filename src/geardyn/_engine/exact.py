"""``simulate(..., solver=solvers.Exact())``: the exact contact solution as a Trajectory (private).

The LTV model with a backlash is linear between events, and ``geardyn._ltv.contact`` solves
it exactly. This module runs it for every pair of a batch and gives the same result object
as the compiled engine: the per-cycle extrema, the separated fraction and the impacts, the
contact events (tooth-pair index 2, :class:`geardyn.codes.ContactState` before and after),
and the record of the last cycles (the contact state from the sign of delta - eps, the mesh
force of the flank in contact, the kinematic friction coefficients on it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._ltv.contact import exact_contact_run
from .._model.mesh import MeshCycle
from .._model.pair import GearPair
from ..codes import ContactState, FailureCode
from ..errors import ParameterError
from ..models import LTV
from ..status import Status
from .spec import RunSpec
from .trajectory import Trajectory

__all__ = ["run_exact", "check_exact"]

_APART, _DRIVE, _BACK = int(ContactState.APART), int(ContactState.DRIVE), int(ContactState.BACK)
#: contact events of the exact run: (state before, state after)
_SWITCHES = {
    "separation": (_DRIVE, _APART),
    "drive_impact": (_APART, _DRIVE),
    "back_impact": (_APART, _BACK),
    "back_separation": (_BACK, _APART),
}


def check_exact(pairs: Sequence[GearPair], spec: RunSpec) -> None:
    """Refuse, before any work, what the exact solution does not cover."""
    if not isinstance(spec.model, LTV):
        raise ParameterError(
            "model", spec.model.label, "'ltv' with solvers.Exact()",
            "the NLTV model is not piecewise linear; use RK4() or DoPri5()",
        )  # fmt: skip
    if spec.steady is not None:
        raise ParameterError(
            "steady_state", spec.steady, "None with solvers.Exact() (it runs the cycles asked)"
        )
    for i, p in enumerate(pairs):
        if p.backlash is None:
            raise ParameterError(
                f"pairs[{i}].backlash" if len(pairs) > 1 else "GearPair.backlash", None,
                "a backlash (m) with solvers.Exact()",
                "the linear mesh has its exact solution in geardyn.ltv_response",
            )  # fmt: skip


def run_exact(
    pairs: Sequence[GearPair], spec: RunSpec, initial: Sequence[Sequence[float]] | None
) -> list[Trajectory]:
    """One exact run per pair (validated by :func:`check_exact`)."""
    out = []
    for k, pair in enumerate(pairs):
        start = None if initial is None else (float(initial[k][0]), float(initial[k][1]))
        out.append(_one(pair, spec, start))
    return out


def _one(pair: GearPair, spec: RunSpec, start) -> Trajectory:
    rec = spec.record
    s = rec.samples_per_cycle
    try:
        ex = exact_contact_run(
            pair,
            cycles=spec.cycles,
            initial=start,
            friction="kinematic",
            samples_per_cycle=s if s >= 2 else None,
            graze_tol=spec.solver.graze_tol,
            divergence=spec.divergence,
        )
    except ParameterError as exc:
        raise ParameterError(
            exc.field.replace("exact_contact_run(pair)", "GearPair"), exc.value, exc.allowed,
            exc.hint,
        ) from None  # fmt: skip
    cyc = MeshCycle(pair)
    tc = cyc.t_c
    n = ex.cycles
    # the record: the last kept cycles of the samples (the exact run samples every cycle)
    kept = rec.kept_cycles(spec.cycles) if s >= 2 else 0
    if kept and ex.time is not None:
        t_all, d_all, v_all = ex.time, ex.delta, ex.delta_dot
        first = max(n - kept, 0) * s
        last = n * s
        time, delta, ddot = t_all[first:last], d_all[first:last], v_all[first:last]
    else:
        time = delta = ddot = np.zeros(0)
    phase = np.mod(time / tc, 1.0)
    x = delta - cyc.static_te(time)
    xd = ddot - cyc.static_te_rate(time)
    b = pair.backlash
    contact = np.where(x > 0.0, _DRIVE, np.where(x < -b, _BACK, _APART)).astype(np.int8)
    k, c = cyc.stiffness(time), cyc.damping(time)
    force = np.where(contact == _DRIVE, k * x + c * xd, 0.0)
    force = np.where(contact == _BACK, k * (x + b) + c * xd, force)
    mu = _kinematic_mu(pair, cyc, time, contact, force)
    # the contact events
    times, old, new = [], [], []
    for t, kind in ex.events:
        if kind in _SWITCHES:
            times.append(t)
            old.append(_SWITCHES[kind][0])
            new.append(_SWITCHES[kind][1])
    events = np.column_stack([times, np.full(len(times), 2.0), old, new]).reshape(-1, 4)
    status = Status(ex.status)
    impacts = np.column_stack([ex.drive_impacts, ex.back_impacts]).astype(np.int64)
    return Trajectory(
        pair=pair,
        model=spec.model,
        solver=spec.solver,
        status=status,
        failure=FailureCode.NONE if status != Status.FAILED else FailureCode.EVENT_STORM,
        message=ex.message,
        cycles=n,
        time=time,
        phase=phase,
        delta=delta,
        delta_dot=ddot,
        rigid_velocity=np.zeros_like(time),
        rigid_extra=np.zeros_like(time),
        mu=mu,
        contact=contact,
        recorded_mesh_force=force,
        cycle_separated=np.asarray(ex.separated_fraction, dtype=float),
        cycle_impacts=impacts,
        cycle_max=np.asarray(ex.delta_max, dtype=float),
        cycle_min=np.asarray(ex.delta_min, dtype=float),
        events=events,
        n_events=len(times),
        steps=0,
        rhs_evaluations=0,
        rejected_steps=0,
        period=0,
        samples_per_cycle=s if kept else 0,
        final_state=np.asarray(ex.final_state, dtype=float),
        settings={**spec.settings(), "divergence": spec.divergence},
    )


def _kinematic_mu(pair, cyc, time, contact, force) -> np.ndarray:
    """Friction coefficients of the two pairs at the samples: the law at the kinematic
    sliding velocity of the flank in contact, zero apart or without load."""
    con = cyc.contact(time)
    back = (contact == _BACK)[:, None]
    xi_p = np.where(back, pair.xi_start + pair.xi_end - con.xi_p, con.xi_p)
    xi_g = pair.line_of_action_length - xi_p
    vs = xi_g * pair.omega_gear - xi_p * pair.omega_pinion
    mu = pair.friction.mu_bound * np.sign(vs)
    loaded = np.where(
        contact == _DRIVE, force > 0.0, np.where(contact == _BACK, force < 0.0, False)
    )
    return np.where(con.in_contact & loaded[:, None], mu, 0.0)
