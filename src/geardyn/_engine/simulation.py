"""Time integration verbs: :func:`simulate` (one pair) and :func:`simulate_many` (a batch).

Both run the same compiled kernel (numba, parallel over points), so a batch gives the
same numbers as a loop of single runs, for any number of threads.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .._model.pair import GearPair
from ..errors import ParameterError, check_int, check_memory, check_real, checked_keywords
from ..models import Model, RigidBody, make_model
from ..solvers import DoPri5, Record, Solver, SteadyState
from .trajectory import Trajectory

__all__ = ["simulate", "simulate_many"]


@checked_keywords
def simulate(
    pair: GearPair,
    *,
    model: str | Model = "nltv",
    rigid_body: str | RigidBody | None = None,
    cycles: int = 300,
    solver: Solver | None = None,
    steady_state: SteadyState | bool | None = None,
    record: Record | None = None,
    initial: str | tuple[float, float] = "static",
    divergence: float | None = None,
    event_tol: float = 1e-12,
    threads: int | None = None,
) -> Trajectory:
    """Integrate the equations of motion of one gear pair in time.

    Parameters
    ----------
    pair : GearPair
        Every stiffness model (Rectangular, FourierSeries, Sampled) and friction law
        (NoFriction, Coulomb, Arctan, KelleyLemanski) is supported.
    model : {"ltv", "nltv"} or geardyn.models.Model
        "ltv": friction from the kinematic sliding velocity (eq. 6/7); "nltv" (default):
        friction from the instantaneous sliding velocity (eqs. 4, 5, 22).
    rigid_body : {"project", "filter", "ground"} or geardyn.models.RigidBody, optional
        Rigid-body treatment of the NLTV model (default "project"); not allowed for LTV.
    cycles : int
        Mesh cycles to integrate (>= 1), or the budget when ``steady_state`` is set.
    solver : geardyn.solvers.RK4 or geardyn.solvers.DoPri5, optional
        Default ``DoPri5()`` (rtol 1e-8).
    steady_state : SteadyState or bool, optional
        Stop once successive cycles agree (True: ``SteadyState()``).
    record : Record, optional
        What to keep of the time history (default ``Record()``: 64 samples per cycle over
        the last 20 cycles).
    initial : "static" or (delta0, delta_dot0)
        "static" (default): rest at the static deflection
        ``delta0 = eps_mean + (N + f_mean) / k_mean`` (f_mean the cycle mean of the
        kinematic friction term), ``delta_dot0 = 0`` (paper section 7.1). Otherwise the
        initial DTE (m) and its rate (m/s). Filter states start at zero (the rigid body at
        rest); the "ground" spring starts pre-twisted by the mean friction torque it carries
        (and the static deflection includes that torque).
    divergence : float, optional
        Divergence threshold, m (> 0): the run stops with status "diverged" once
        ``|delta|`` or ``|delta'| / omega_n`` exceeds it. Default: 1000 times the static
        deflection scale ``N / k_min + max |eps|`` of the pair.
    event_tol : float
        Time tolerance of the friction events, s (> 0, default 1e-12).
    threads : int, optional
        numba threads for this call (default: numba's current setting).

    Returns
    -------
    Trajectory
        With ``status`` and ``message``:

        * "ok": the run used its ``cycles`` (or, with ``steady_state``, stopped once
          periodic), and its response is not still growing;
        * "not_converged": the response had not settled. Either the steady-state test
          did not pass within the budget, or the per-cycle peak-to-peak
          (``cycle_max - cycle_min``) was still growing at the end: by more than a
          factor ``1 + 1e-3`` per cycle at each of the last 8 cycles (each compared with
          the cycle two before, so that a period-2 alternation neither counts as growth
          nor hides it; fewer cycles for a shorter run, none below 3 cycles). The
          message then says "still growing by a factor g per cycle over the last k
          cycles after N cycles", g the geometric mean over those cycles
          (``growth_per_cycle(8)``), which for a point inside an LTV instability zone is
          its largest |Floquet multiplier| once the unstable mode dominates. A response
          still building up (from rest, towards a stable periodic state) that fast is
          "not_converged" too: it is not settled, and a longer run settles or diverges.
          A decaying response is never flagged, so "ok" after a fixed window does not
          mean settled (``steady_state`` tests that). The tolerance: 1e-3 per cycle is
          far above the integration error of the extrema and above what ``SteadyState``
          accepts; slower growth needs thousands of cycles to show (``geardyn.floquet``
          gives the exact multipliers);
        * "diverged": ``|delta|`` or ``|delta'| / omega_n`` exceeded ``divergence``;
        * "failed": the solver broke down (``failure`` says why).

    Raises
    ------
    ParameterError
        For invalid arguments (naming the argument), before any work starts; also for a
        run that would take more than 1e10 steps (``cycles`` times the steps per mesh
        cycle, which grow like ``f_n / f_mesh`` at low speed), naming ``cycles`` or
        ``GearPair.speed_rpm`` with the estimate.
    KeyboardInterrupt
        On Ctrl-C: the compiled run stops within a few thousand steps (a millisecond or
        so) and nothing is returned.
    """
    if not isinstance(pair, GearPair):
        raise ParameterError("pair", pair, "a geardyn.GearPair")
    return simulate_many(
        [pair],
        model=model,
        rigid_body=rigid_body,
        cycles=cycles,
        solver=solver,
        steady_state=steady_state,
        record=record,
        initial=initial,
        divergence=divergence,
        event_tol=event_tol,
        threads=threads,
    )[0]


@checked_keywords
def simulate_many(
    pairs: Sequence[GearPair],
    *,
    model: str | Model = "nltv",
    rigid_body: str | RigidBody | None = None,
    cycles: int = 300,
    solver: Solver | None = None,
    steady_state: SteadyState | bool | None = None,
    record: Record | None = None,
    initial: str | tuple[float, float] | Sequence[tuple[float, float]] = "static",
    divergence: float | None = None,
    event_tol: float = 1e-12,
    threads: int | None = None,
) -> list[Trajectory]:
    """Integrate many gear pairs at once, in parallel over the pairs.

    Same parameters as :func:`simulate`, with ``pairs`` a sequence of GearPair and
    ``initial`` either "static", one (delta0, delta_dot0) for all, or one per pair. Every
    point gets its own status: a diverging point does not affect the others.

    Returns
    -------
    list of Trajectory
        One per pair, in order.
    """
    if isinstance(pairs, GearPair) or not isinstance(pairs, Sequence):
        raise ParameterError("pairs", pairs, "a sequence of geardyn.GearPair")
    pairs = list(pairs)
    if not pairs:
        raise ParameterError("pairs", pairs, "a non-empty sequence of geardyn.GearPair")
    for i, p in enumerate(pairs):
        if not isinstance(p, GearPair):
            raise ParameterError(f"pairs[{i}]", p, "a geardyn.GearPair")
    mdl = make_model(model, rigid_body)
    cycles = check_int("cycles", cycles, lo=1)
    if solver is None:
        solver = DoPri5()
    if not isinstance(solver, Solver):
        raise ParameterError(
            "solver", solver, "a geardyn.solvers.RK4(...) or geardyn.solvers.DoPri5(...)"
        )
    if steady_state is True:
        steady_state = SteadyState()
    elif steady_state is False:
        steady_state = None
    if steady_state is not None and not isinstance(steady_state, SteadyState):
        raise ParameterError("steady_state", steady_state, "None, a bool or a SteadyState")
    if record is None:
        record = Record()
    if not isinstance(record, Record):
        raise ParameterError("record", record, "a geardyn.solvers.Record")
    if divergence is not None:
        divergence = check_real("divergence", divergence, lo=0.0, lo_open=True)
    event_tol = check_real("event_tol", event_tol, lo=0.0, lo_open=True)
    if threads is not None:
        threads = check_int("threads", threads, lo=1)
        import numba

        if threads > numba.config.NUMBA_NUM_THREADS:
            raise ParameterError(
                "threads", threads, f"at most {numba.config.NUMBA_NUM_THREADS} on this machine"
            )
    init = _initial(initial, len(pairs))
    _check_memory(len(pairs), cycles, record)
    from .pack import check_cost

    check_cost(pairs, mdl, solver, cycles)

    from .run import run
    from .spec import RunSpec

    spec = RunSpec(mdl, solver, steady_state, record, cycles, divergence, event_tol)
    return run(pairs, spec, init, threads)


#: doubles per recorded sample (delta, delta_dot, rigid-body velocity and extra, mu_1, mu_2,
#: contact state, mesh force)
_SAMPLE_DOUBLES = 8


def _check_memory(n: int, cycles: int, record: Record) -> None:
    """Refuse, before any work, a run whose result arrays cannot fit in memory."""
    per_cycle = 16.0 * cycles  # per-cycle extrema of delta
    samples = 8.0 * _SAMPLE_DOUBLES * record.samples_per_cycle * record.kept_cycles(cycles)
    events = 40.0 * record.events
    need = n * (per_cycle + samples + events)
    if samples >= max(per_cycle, events):
        check_memory("record", record, need, "record fewer samples or cycles, or split the run")
    else:
        check_memory("cycles", cycles, need, "each cycle keeps 16 bytes per point")


def _initial(initial: Any, n: int) -> list[tuple[float, float]] | None:
    if isinstance(initial, str):
        if initial != "static":
            raise ParameterError("initial", initial, "'static' or (delta0 m, delta_dot0 m/s)")
        return None
    try:
        seq = list(initial)
    except TypeError:
        raise ParameterError("initial", initial, "'static' or (delta0 m, delta_dot0 m/s)") from None
    if len(seq) == 2 and all(not isinstance(v, Sequence) for v in seq):
        d0 = check_real("initial[0]", seq[0])
        v0 = check_real("initial[1]", seq[1])
        return [(d0, v0)] * n
    if len(seq) != n:
        raise ParameterError("initial", initial, f"one (delta0, delta_dot0) per pair ({n})")
    out = []
    for i, item in enumerate(seq):
        try:
            d0, v0 = item
        except (TypeError, ValueError):
            raise ParameterError(f"initial[{i}]", item, "(delta0 m, delta_dot0 m/s)") from None
        out.append((check_real(f"initial[{i}][0]", d0), check_real(f"initial[{i}][1]", v0)))
    return out
