"""Run-up and run-down frequency responses: :func:`frequency_response` (private).

A frequency response is a continuation over speed: each speed's run starts from the end
state of the previous speed's run (docs/conventions.md §9.1, "Frequency response"), in
increasing speed for the run-up and in decreasing speed for the run-down, so that a
system with coexisting responses shows each branch where the sweep direction reaches it
(hysteresis and jumps). The runs are those of :func:`geardyn.simulate` with
``initial=`` the previous :attr:`~geardyn.Trajectory.final_state`; the numbers are the
same, bit for bit.

All speeds are packed once (the whole input is validated, and refused, before any run);
each step then runs one point per direction. With both directions the two chains are
independent: they run in two threads, one compiled trajectory each (two cores), where
the threading layer allows concurrent kernels, else as one batch of two per step.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import math
import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import datasets
from .._model.pair import GearPair
from ..codes import FailureCode
from ..errors import ParameterError, check_int, check_real, checked_keywords
from ..models import Model, RigidBody, make_model
from ..solvers import DoPri5, Record, Solver
from ..status import Status
from .pack import Batch, check_cost, pack
from .run import _POLL, _overlap_allowed, carry, execute, interruptible
from .simulation import state_names
from .spec import RunSpec
from .trajectory import Trajectory, _model_dict

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = [
    "frequency_response",
    "DIRECTIONS",
    "STARTS",
    "JUMP_THRESHOLD",
    "P2P_CYCLES",
    "SAMPLES_PER_CYCLE",
]

#: the values of ``direction`` ("both": the run-up and the run-down)
DIRECTIONS = ("up", "down", "both")
#: how a point started (the categories of the ``start`` variable)
STARTS = ("static", "previous")
#: default relative threshold of a jump of the peak-to-peak between neighbouring speeds
JUMP_THRESHOLD = 0.5
#: default number of final cycles of the peak-to-peak
P2P_CYCLES = 10
#: samples per mesh cycle recorded for the mean and RMS (the extrema come from every step)
SAMPLES_PER_CYCLE = 64
#: statuses after which the next speed restarts from the static start
_RESTART = (Status.DIVERGED, Status.FAILED)
#: at most this many messages of points that are not "ok" kept per direction (attrs)
_MESSAGES_KEPT = 50


@checked_keywords
def frequency_response(
    pair: GearPair,
    *,
    speed_rpm: Sequence[float],
    direction: str = "both",
    cycles: int = 200,
    p2p_cycles: int | None = None,
    model: str | Model = "nltv",
    rigid_body: str | RigidBody | None = None,
    solver: Solver | None = None,
    record_cycles: int | None = None,
    jump_threshold: float = JUMP_THRESHOLD,
    divergence: float | None = None,
    event_tol: float = 1e-12,
    progress: bool = False,
    threads: int | None = None,
) -> xr.Dataset:
    """Run-up and run-down frequency response of a gear pair (time integration).

    For each speed of ``speed_rpm`` (sorted), a run of ``cycles`` mesh cycles of
    :func:`geardyn.simulate` that starts from the end state of the run at the previous
    speed: in increasing speed for the run-up ("up"), in decreasing speed for the
    run-down ("down"). The first speed of each direction starts from the static start.
    A linear mesh has one periodic response per speed, and both directions give it once
    the transients have decayed; with contact loss (``GearPair.backlash``) responses
    can coexist, and the two directions then follow different branches, with jumps
    between them.

    A point that ends "diverged" or "failed" has no end state to continue from: it is
    recorded with its status (its numbers NaN), and the next speed restarts from the
    static start (the ``start`` variable says which points did). A "not_converged" point
    (still growing at its end) is continued from, as any finite end state.

    Parameters
    ----------
    pair : GearPair
        The pair; its ``speed_rpm`` is replaced by each speed.
    speed_rpm : sequence of float
        Pinion speeds, rpm: finite, > 0, distinct (any order; they are sorted).
    direction : {"both", "up", "down"}
        The sweep directions (default "both").
    cycles : int
        Mesh cycles run at each speed (>= 1, default 200).
    p2p_cycles : int, optional
        The peak-to-peak, maximum and minimum are over the last ``p2p_cycles`` cycles of
        each run (1 to ``cycles``; default :data:`P2P_CYCLES` (10), or ``cycles`` if fewer).
    model : {"ltv", "nltv"} or geardyn.models.Model
        As for :func:`geardyn.simulate` (default "nltv").
    rigid_body : {"project", "filter", "ground"} or geardyn.models.RigidBody, optional
        NLTV only, as for :func:`geardyn.simulate`; the whole state (filter or ground
        states included) is carried from speed to speed.
    solver : geardyn.solvers.RK4 or geardyn.solvers.DoPri5, optional
        Default ``DoPri5()``.
    record_cycles : int, optional
        The mean and the RMS are over the last ``record_cycles`` cycles, from
        :data:`SAMPLES_PER_CYCLE` (64) samples per cycle (1 to ``cycles``; default
        ``p2p_cycles``).
    jump_threshold : float
        Relative threshold of a jump (> 0, default 0.5): a point is marked where its
        peak-to-peak and that of the point the same sweep reached it from (the next lower
        speed going up, the next higher going down) differ by a factor above
        ``1 + jump_threshold``. Only points whose peak-to-peak and whose predecessor's are
        both numbers can be marked. A steep but continuous slope on a coarse grid is
        marked too: a jump that is physics shows up in one direction only (a linear mesh
        marks the same points in both).
    divergence : float, optional
        Divergence threshold of each run, m (> 0; default as for :func:`geardyn.simulate`).
    event_tol : float
        Time tolerance of located events, s (> 0, default 1e-12).
    progress : bool
        Show a progress bar (tqdm), one tick per point (default False).
    threads : int, optional
        numba threads (default: numba's setting). A direction is a chain of runs, one
        trajectory at a time: "both" uses two cores, one direction one.

    Returns
    -------
    xarray.Dataset
        Dimensions ``direction`` ("up", "down"; those requested) and ``speed_rpm``
        (increasing, whatever the direction), with the coordinate ``mesh_frequency_hz``
        along ``speed_rpm``. Variables: ``peak_to_peak``, ``delta_max``, ``delta_min``
        (over the last ``p2p_cycles`` cycles, from every step), ``mean`` and ``rms``
        (RMS of delta about its mean, over the last ``record_cycles`` cycles), all m and
        NaN where the point diverged or failed; ``growth_per_cycle``; ``status`` and
        ``reason`` (categorical, :mod:`geardyn.datasets`); ``cycles_run``; ``steps``;
        ``start`` (categorical: "static" or "previous"); ``jump`` (bool, see
        ``jump_threshold``); ``initial_state`` and ``final_state`` (dimension ``state``,
        the engine's state vector, with its ``state_units``). Attributes: the pair
        (``pair``, JSON), the model and solver, ``settings_json``, ``jump_threshold``,
        ``jumps_json`` (per direction, each jump as [from rpm, to rpm, p2p from, p2p to])
        and ``messages_json`` (the messages of points that are not "ok"). Every
        variable has ``units`` and ``long_name``; the dataset saves with ``to_netcdf``.

    Raises
    ------
    ParameterError
        For any invalid argument, naming it, before any run: also for a pair the engine
        cannot run (e.g. ``GearPair.backlash`` while contact loss is not integrated) and
        for a budget out of reach (as :func:`geardyn.simulate`).
    KeyboardInterrupt
        On Ctrl-C: the runs stop within a second and nothing is returned.
    """
    if not isinstance(pair, GearPair):
        raise ParameterError("pair", pair, "a geardyn.GearPair")
    speeds = _check_speeds(speed_rpm)
    if not isinstance(direction, str) or direction not in DIRECTIONS:
        raise ParameterError("direction", direction, f"one of {list(DIRECTIONS)}")
    cycles = check_int("cycles", cycles, lo=1)
    p2p_cycles = min(P2P_CYCLES, cycles) if p2p_cycles is None else p2p_cycles
    p2p_cycles = check_int("p2p_cycles", p2p_cycles, lo=1, hi=cycles)
    record_cycles = p2p_cycles if record_cycles is None else record_cycles
    record_cycles = check_int("record_cycles", record_cycles, lo=1, hi=cycles)
    mdl = make_model(model, rigid_body)
    if solver is None:
        solver = DoPri5()
    if not isinstance(solver, Solver):
        raise ParameterError(
            "solver", solver, "a geardyn.solvers.RK4(...) or geardyn.solvers.DoPri5(...)"
        )
    jump_threshold = check_real("jump_threshold", jump_threshold, lo=0.0, lo_open=True)
    if divergence is not None:
        divergence = check_real("divergence", divergence, lo=0.0, lo_open=True)
    event_tol = check_real("event_tol", event_tol, lo=0.0, lo_open=True)
    if not isinstance(progress, bool | np.bool_):
        raise ParameterError("progress", progress, "True or False")
    if threads is not None:
        threads = check_int("threads", threads, lo=1)
        import numba

        if threads > numba.config.NUMBA_NUM_THREADS:
            raise ParameterError(
                "threads", threads, f"at most {numba.config.NUMBA_NUM_THREADS} on this machine"
            )
    pairs = []
    for i, s in enumerate(speeds):
        try:
            pairs.append(pair.replace(speed_rpm=float(s)))
        except ParameterError as exc:
            raise ParameterError(f"speed_rpm[{i}]", float(s), exc.allowed, exc.hint) from None
    check_cost(pairs, mdl, solver, cycles)
    record = Record(samples_per_cycle=SAMPLES_PER_CYCLE, cycles=record_cycles, events=0)
    spec = RunSpec(mdl, solver, None, record, cycles, divergence, event_tol)
    batch = pack(pairs, spec, None)  # every speed at its static start; refuses what it cannot run

    dirs = ["up", "down"] if direction == "both" else [direction]
    n = len(pairs)
    orders = [np.arange(n) if d == "up" else np.arange(n)[::-1] for d in dirs]
    bar = _progress_bar(n * len(dirs), progress)
    try:
        points = _run_chains(batch, pairs, spec, orders, p2p_cycles, threads, bar)
    finally:
        if bar is not None:
            bar.close()
    settings = {
        "direction": direction,
        "cycles": cycles,
        "p2p_cycles": p2p_cycles,
        "record_cycles": record_cycles,
        "samples_per_cycle": SAMPLES_PER_CYCLE,
        "jump_threshold": jump_threshold,
        "divergence": divergence,
        "event_tol": event_tol,
        "restart": "static start after a diverged or failed point",
    }
    return _dataset(pair, mdl, solver, speeds, pairs, dirs, points, settings)


# ---------------------------------------------------------------------------- inputs
def _check_speeds(speed_rpm: Any) -> np.ndarray:
    allowed = "a non-empty sequence of distinct finite speeds > 0, rpm"
    if isinstance(speed_rpm, str) or np.ndim(speed_rpm) != 1:
        raise ParameterError("speed_rpm", speed_rpm, allowed)
    values = list(speed_rpm)
    if not values:
        raise ParameterError("speed_rpm", speed_rpm, allowed)
    out = np.array(
        [check_real(f"speed_rpm[{i}]", v, lo=0.0, lo_open=True) for i, v in enumerate(values)]
    )
    out = np.sort(out)
    if np.any(np.diff(out) == 0.0):
        dup = float(out[np.nonzero(np.diff(out) == 0.0)[0][0]])
        raise ParameterError("speed_rpm", speed_rpm, allowed, f"{dup:g} rpm is given twice")
    return out


def _progress_bar(total: int, progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="pt", desc="frequency response", smoothing=0.1)


# ---------------------------------------------------------------------------- runs
@dataclasses.dataclass
class _Point:
    """What a frequency response keeps of one run."""

    status: Status
    failure: FailureCode
    message: str
    start: str
    peak_to_peak: float
    delta_max: float
    delta_min: float
    mean: float
    rms: float
    growth: float
    separated: float
    drive_impacts: float
    back_impacts: float
    cycles: int
    steps: int
    initial: np.ndarray
    final: np.ndarray


def _point(tr: Trajectory, start: str, x0: np.ndarray, p2p_cycles: int) -> _Point:
    nan = math.nan
    p2p = dmax = dmin = mean = rms = sep = imp_d = imp_b = nan
    if tr.status not in _RESTART:
        sep = tr.separated_fraction(p2p_cycles)
        imp_d, imp_b = tr.impacts_per_cycle(p2p_cycles)
        done = tr.cycles
        k = min(p2p_cycles, done) if done else 0
        hi = tr.cycle_max[done - k : done] if k else tr.cycle_max[:1]
        lo = tr.cycle_min[done - k : done] if k else tr.cycle_min[:1]
        dmax, dmin = float(np.max(hi)), float(np.min(lo))
        p2p = dmax - dmin
        d = tr.delta[np.isfinite(tr.delta)]
        if d.size:
            mean = float(np.mean(d))
            rms = float(np.sqrt(np.mean((d - mean) ** 2)))
    return _Point(
        status=tr.status,
        failure=tr.failure,
        message=tr.message,
        start=start,
        peak_to_peak=p2p,
        delta_max=dmax,
        delta_min=dmin,
        mean=mean,
        rms=rms,
        growth=tr.growth_per_cycle(),
        separated=sep,
        drive_impacts=imp_d,
        back_impacts=imp_b,
        cycles=tr.cycles,
        steps=tr.steps,
        initial=x0,
        final=np.asarray(tr.final_state, dtype=float).copy(),
    )


class _Chains:
    """Sweep chains (one per direction): each step runs the next point of every chain,
    from the previous point's end state (or the static start)."""

    def __init__(self, batch: Batch, pairs: list[GearPair], spec: RunSpec, p2p_cycles: int,
                 bar: Any) -> None:  # fmt: skip
        self.batch, self.pairs, self.spec, self.p2p_cycles = batch, pairs, spec, p2p_cycles
        self.bar = bar
        self.lock = threading.Lock()

    def run(self, orders: list[np.ndarray], steps: range, last: list[_Point | None],
            out: list[list[_Point | None]], threads: int | None) -> None:  # fmt: skip
        """Run ``steps`` of the chains ``orders`` (``last``: each chain's previous point,
        updated; ``out[c][j]``: the point of chain c at step j)."""
        for j in steps:
            idx = np.array([o[j] for o in orders])
            sub = self.batch.take(idx)
            starts = []
            for c, prev in enumerate(last):
                if _continues(prev):
                    sub.X0[c] = prev.final  # type: ignore[union-attr]
                    starts.append("previous")
                else:
                    starts.append("static")
            x0 = sub.X0.copy()
            trajs = execute(sub, [self.pairs[i] for i in idx], self.spec, threads)
            for c, tr in enumerate(trajs):
                pt = _point(tr, starts[c], x0[c], self.p2p_cycles)
                out[c][j] = pt
                last[c] = pt
            if self.bar is not None:
                with self.lock:
                    self.bar.update(len(orders))


def _continues(prev: _Point | None) -> bool:
    """True if the next speed starts from ``prev``'s end state."""
    return (
        prev is not None and prev.status not in _RESTART and bool(np.all(np.isfinite(prev.final)))
    )


def _run_chains(batch: Batch, pairs: list[GearPair], spec: RunSpec, orders: list[np.ndarray],
                p2p_cycles: int, threads: int | None, bar: Any) -> list[list[_Point]]:  # fmt: skip
    """Every point of every chain, in the chains' order."""
    n = len(pairs)
    chains = _Chains(batch, pairs, spec, p2p_cycles, bar)
    out: list[list[_Point | None]] = [[None] * n for _ in orders]
    last: list[_Point | None] = [None] * len(orders)
    if len(orders) == 1 or (threads is not None and threads < 2):
        chains.run(orders, range(n), last, out, threads)
        return out  # type: ignore[return-value]
    # where two kernels may run at once (from the main thread, with a threading layer
    # that accepts it: run._overlap_allowed), one thread per chain; numba's threading
    # layer is known only once a parallel kernel has run, so a process's first frequency
    # response runs its first step as one batch
    first = 0
    if not _overlap_allowed():
        chains.run(orders, range(1), last, out, threads)
        first = 1
    if n > first and _overlap_allowed():
        # the chains are independent: one thread each, one compiled trajectory at a time
        def one(c: int) -> None:
            chains.run([orders[c]], range(first, n), [last[c]], [out[c]], 1)

        with (
            ThreadPoolExecutor(max_workers=len(orders), thread_name_prefix="geardyn-frf") as ex,
            interruptible(),
        ):
            futs = [ex.submit(carry(one), c) for c in range(len(orders))]
            # wait a poll period at a time, so that the main thread sees an interrupt
            # (a signal, or _thread.interrupt_main) while the workers run; an error in
            # one chain stops the other (the section sets the flag on the way out)
            pending = set(futs)
            while pending:
                done, pending = concurrent.futures.wait(
                    futs, timeout=_POLL, return_when=concurrent.futures.FIRST_EXCEPTION
                )
                for fut in done:
                    fut.result()  # raises the chain's error
    else:
        chains.run(orders, range(first, n), last, out, threads)
    return out  # type: ignore[return-value]


# ---------------------------------------------------------------------------- result
def _jumps(p2p: np.ndarray, order: np.ndarray, threshold: float) -> np.ndarray:
    """Per point (speed order), True where the sweep ``order`` reached it by a jump."""
    out = np.zeros(p2p.size, dtype=bool)
    for a, b in zip(order[:-1], order[1:], strict=True):
        pa, pb = p2p[a], p2p[b]
        if np.isfinite(pa) and np.isfinite(pb) and min(pa, pb) >= 0.0:
            big, small = max(pa, pb), min(pa, pb)
            out[b] = big > (1.0 + threshold) * small
    return out


def _meta(units: str, long_name: str, **extra: Any) -> dict[str, Any]:
    return {"units": units, "long_name": long_name, **extra}


#: units of the engine's states, by name (docs/conventions.md §6)
_STATE_UNITS = {"delta": "m", "s": "m"}


def _dataset(base: GearPair, mdl: Model, solver: Solver, speeds: np.ndarray,
             pairs: list[GearPair], dirs: list[str], points: list[list[_Point]],
             settings: dict[str, Any]) -> xr.Dataset:  # fmt: skip
    import xarray as xr

    n, m = len(pairs), len(dirs)
    names = state_names(mdl)
    # points[c] is in sweep order; by speed index:
    by_speed: list[list[_Point]] = []
    for d, pts in zip(dirs, points, strict=True):
        by_speed.append(pts if d == "up" else pts[::-1])

    def grid(attr: str, dtype: Any = float) -> np.ndarray:
        return np.array([[getattr(p, attr) for p in row] for row in by_speed], dtype=dtype)

    p2p = grid("peak_to_peak")
    jump = np.zeros((m, n), dtype=bool)
    jumps: dict[str, list[list[float]]] = {}
    messages: dict[str, dict[str, str]] = {}
    for c, d in enumerate(dirs):
        order = np.arange(n) if d == "up" else np.arange(n)[::-1]
        jump[c] = _jumps(p2p[c], order, settings["jump_threshold"])
        jumps[d] = []
        for b in np.nonzero(jump[c])[0]:
            a = b - 1 if d == "up" else b + 1
            jumps[d].append([float(speeds[a]), float(speeds[b]), float(p2p[c, a]),
                             float(p2p[c, b])])  # fmt: skip
        bad = [(s, p) for s, p in zip(speeds, by_speed[c], strict=True) if p.status != Status.OK]
        messages[d] = {f"{s:g}": f"{p.status}: {p.message}" for s, p in bad[:_MESSAGES_KEPT]}
        if len(bad) > _MESSAGES_KEPT:
            messages[d]["more"] = f"{len(bad) - _MESSAGES_KEPT} more points not ok"

    status, status_attrs = datasets.encode(grid("status", object), datasets.STATUS_NAMES)
    reason, reason_attrs = datasets.encode(
        [[p.failure.label for p in row] for row in by_speed], FailureCode.labels()
    )
    start, start_attrs = datasets.encode(grid("start", object), STARTS)
    x0 = np.array([[p.initial for p in row] for row in by_speed], dtype=float)
    xf = np.array([[p.final for p in row] for row in by_speed], dtype=float)
    p2pc, recc = settings["p2p_cycles"], settings["record_cycles"]
    nonum = " (NaN where the point diverged or failed)"
    dims = ("direction", "speed_rpm")
    sdims = ("direction", "speed_rpm", "state")
    flags = "status reason"
    data = {
        "peak_to_peak": (
            dims,
            p2p,
            _meta(
                "m",
                f"peak-to-peak DTE over the last {p2pc} mesh cycles{nonum}",
                ancillary_variables=flags,
            ),
        ),  # fmt: skip
        "delta_max": (
            dims,
            grid("delta_max"),
            _meta(
                "m",
                f"largest delta over the last {p2pc} mesh cycles{nonum}",
                ancillary_variables=flags,
            ),
        ),  # fmt: skip
        "delta_min": (
            dims,
            grid("delta_min"),
            _meta(
                "m",
                f"smallest delta over the last {p2pc} mesh cycles{nonum}",
                ancillary_variables=flags,
            ),
        ),  # fmt: skip
        "mean": (
            dims,
            grid("mean"),
            _meta(
                "m", f"mean DTE over the last {recc} mesh cycles{nonum}", ancillary_variables=flags
            ),
        ),  # fmt: skip
        "rms": (
            dims,
            grid("rms"),
            _meta(
                "m",
                f"RMS of delta about its mean over the last {recc} mesh cycles{nonum}",
                ancillary_variables=flags,
            ),
        ),  # fmt: skip
        "growth_per_cycle": (
            dims,
            grid("growth"),
            _meta(
                "1",
                "growth of the per-cycle "
                "peak-to-peak per mesh cycle at the end of the run "
                "(Trajectory.growth_per_cycle)",
            ),
        ),  # fmt: skip
        "status": (
            dims,
            status,
            {
                **status_attrs,
                "long_name": "status of the run at this speed (geardyn.Status)",
                "ancillary_variables": "reason",
            },
        ),  # fmt: skip
        "reason": (
            dims,
            reason,
            {
                **reason_attrs,
                "long_name": "why the run failed (geardyn.codes.FailureCode; 'none' unless failed)",
            },
        ),  # fmt: skip
        "separated_fraction": (
            dims,
            grid("separated"),
            _meta(
                "1",
                f"fraction of the last {p2pc} mesh cycles with the teeth apart "
                f"(0 for the linear mesh){nonum}",
            ),
        ),  # fmt: skip
        "drive_impacts": (
            dims,
            grid("drive_impacts"),
            _meta("1", f"drive-flank impacts per mesh cycle over the last {p2pc}{nonum}"),
        ),
        "back_impacts": (
            dims,
            grid("back_impacts"),
            _meta("1", f"back-flank impacts per mesh cycle over the last {p2pc}{nonum}"),
        ),
        "cycles_run": (dims, grid("cycles", np.int32), _meta("1", "mesh cycles completed")),
        "steps": (dims, grid("steps", np.float64), _meta("1", "integration steps taken")),
        "start": (
            dims,
            start,
            {
                **start_attrs,
                "long_name": "start of the run: the static "
                "start, or the end state of the previous speed of the sweep",
            },
        ),  # fmt: skip
        "jump": (
            dims,
            jump,
            _meta(
                "1",
                "the peak-to-peak changed by a factor above "
                f"1 + {settings['jump_threshold']:g} from the point the sweep came from "
                "(next lower speed going up, next higher going down)",
            ),
        ),  # fmt: skip
        "initial_state": (sdims, x0, _meta("see state_units", "state at the start of the run")),
        "final_state": (sdims, xf, _meta("see state_units", "state at the end of the run")),
    }
    coords = {
        "direction": (
            "direction",
            np.array(dirs),
            _meta("1", "sweep direction (up: increasing speed, down: decreasing)"),
        ),  # fmt: skip
        "speed_rpm": ("speed_rpm", speeds, _meta("rpm", "pinion speed")),
        "mesh_frequency_hz": (
            "speed_rpm",
            np.array([p.mesh_frequency_hz for p in pairs]),
            _meta("Hz", "mesh frequency"),
        ),
        "state": (
            "state",
            np.array(names),
            _meta("1", "state of the engine (docs/conventions.md section 6)"),
        ),  # fmt: skip
        "state_units": (
            "state",
            np.array([_STATE_UNITS.get(s, "m/s") for s in names]),
            _meta("1", "units of the state"),
        ),
    }
    attrs = {
        **datasets.global_attrs(
            f"geardyn frequency response ({mdl.label})", "geardyn.frequency_response"
        ),
        "geardyn_result": "FrequencyResponse",
        "pair": base.to_json(),
        "model": mdl.label,
        "model_json": json.dumps(_model_dict(mdl)),
        "solver": solver.name,
        "solver_json": json.dumps(dataclasses.asdict(solver)),
        "settings_json": json.dumps(settings),
        "jump_threshold": float(settings["jump_threshold"]),
        "jumps_json": json.dumps(jumps),
        "messages_json": json.dumps(messages),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
