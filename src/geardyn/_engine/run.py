"""Batch runner: pack, call the compiled kernel, unpack into Trajectory objects (private)."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .._model.pair import GearPair
from ..codes import FailureCode
from ..status import Status
from . import kernels as K
from .pack import Batch, pack
from .spec import RunSpec
from .trajectory import Trajectory

_FAIL = {
    FailureCode.STEP_UNDERFLOW: "the adaptive step fell below 1e-14 t_c",
    FailureCode.STEP_BUDGET: "the step budget (DoPri5.max_steps) was exhausted",
    FailureCode.EVENT_STORM: "more than 64 friction events within one step (chattering)",
    FailureCode.NON_FINITE: "non-finite numbers",
}


@contextlib.contextmanager
def _threads(n: int | None) -> Iterator[None]:
    if n is None:
        yield
        return
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(old)


def run(
    pairs: Sequence[GearPair],
    spec: RunSpec,
    initial: Sequence[tuple[float, float]] | None,
    threads: int | None,
) -> list[Trajectory]:
    """Pack, run and unpack a batch (arguments validated by the caller)."""
    n = len(pairs)
    if threads is None and n >= _SPLIT_MIN and _overlap_allowed():
        # two interleaved halves in two threads: one half's packing (Python) overlaps the
        # other's kernel (which releases the GIL); points are independent, so the numbers
        # are those of one batch
        halves = [list(range(0, n, 2)), list(range(1, n, 2))]

        def half(idx: list[int]) -> list[Trajectory]:
            init = None if initial is None else [initial[i] for i in idx]
            sub = [pairs[i] for i in idx]
            return execute(pack(sub, spec, init), sub, spec, None)

        with ThreadPoolExecutor(max_workers=2, thread_name_prefix="geardyn-half") as ex:
            parts = list(ex.map(half, halves))
        out: list[Trajectory] = [None] * n  # type: ignore[list-item]
        for idx, part in zip(halves, parts, strict=True):
            for i, tr in zip(idx, part, strict=True):
                out[i] = tr
        return out
    return execute(pack(pairs, spec, initial), pairs, spec, threads)


#: batches at least this large run as two overlapping halves (see :func:`run`)
_SPLIT_MIN = 64


def _overlap_allowed() -> bool:
    """Overlap only from the main thread (a sweep already overlaps its blocks) and only
    with a threading layer that accepts concurrent parallel kernels (OpenMP, TBB)."""
    return threading.current_thread() is threading.main_thread() and threadsafe_parallel()


def threadsafe_parallel() -> bool:
    """True if numba's threading layer accepts parallel kernels from two threads at once
    (OpenMP and TBB do; the fallback 'workqueue' layer does not)."""
    try:
        import numba

        return numba.threading_layer() in ("omp", "tbb")
    except (ImportError, ValueError):  # no parallel kernel has run yet in this process
        return False


def execute(
    batch: Batch, pairs: Sequence[GearPair], spec: RunSpec, threads: int | None
) -> list[Trajectory]:
    """Run a packed batch and read its results back into Trajectory objects."""
    oi, cmax, cmin, rec, evr, xf = batch.outputs()
    with _threads(threads):
        K.run_batch(
            int(spec.solver.scheme),  # an int: numba compiles the kernel for int64
            batch.P,
            batch.IP,
            batch.SEG,
            batch.KF,
            batch.EF,
            batch.FP,
            batch.FLT,
            batch.X0,
            oi,
            cmax,
            cmin,
            rec,
            evr,
            xf,
        )
    settings = spec.settings()
    return [
        _unpack(
            k,
            pairs[k],
            spec.model,
            spec.solver,
            batch,
            oi,
            cmax,
            cmin,
            rec,
            evr,
            xf,
            # the threshold this run used, m (the default is per pair)
            {**settings, "divergence": float(batch.P[k, K.P_DIV])},
        )  # fmt: skip
        for k in range(len(pairs))
    ]


def _message(status: Status, oi: np.ndarray, batch: Batch, k: int, ncyc: int) -> str:
    if status == Status.OK:
        per = int(oi[K.O_PERIOD])
        if per:
            return f"steady state (period {per}) after {ncyc} cycles"
        return f"{ncyc} cycles integrated"
    if status == Status.DIVERGED:
        thr = batch.P[k, K.P_DIV]
        return (
            f"diverged in cycle {ncyc + 1}: |delta| (or |delta'|/omega_n) exceeded "
            f"{thr:.3g} m ({thr / batch.P[k, K.P_DREF]:.3g} x the static deflection scale); "
            + status.hint
        )
    if status == Status.NOT_CONVERGED:
        return f"no steady state within {ncyc} cycles; " + status.hint
    detail = _FAIL.get(int(oi[K.O_FAIL]), "unknown failure")
    return f"failed in cycle {ncyc + 1}: {detail}; " + status.hint


def _failure(status: Status, code: int) -> FailureCode:
    """Why a run failed (NONE unless it did; UNSPECIFIED for a code the kernel should not
    give)."""
    if status != Status.FAILED:
        return FailureCode.NONE
    return FailureCode(code) if code in _FAIL else FailureCode.UNSPECIFIED


def _unpack(k, pair, model, solver, batch, oi, cmax, cmin, rec, evr, xf, settings) -> Trajectory:
    o = oi[k]
    status = Status.from_code(int(o[K.O_STATUS]))
    ncyc = int(o[K.O_NCYC])
    s = batch.samples_per_cycle
    rc = batch.record_cycles
    tc = batch.P[k, K.P_TC]
    # a run that stopped (diverged, failed) ends inside cycle ``ncyc``; the ring buffer
    # holds the last rc cycles
    stopped = status in (Status.DIVERGED, Status.FAILED)
    last = ncyc if stopped else ncyc - 1
    if s and rc:
        first = max(0, last - rc + 1)
        if settings["steady_state"] is None:
            first = max(first, batch.cycles - rc)
        cyc_idx = np.arange(first, last + 1)
        rows = []
        for n in cyc_idx:
            slot = n % rc
            rows.append(rec[k, slot * s : (slot + 1) * s])
        data = np.concatenate(rows) if rows else np.zeros((0, K.NRV))
        phase = np.tile(np.arange(s) / s, cyc_idx.size)
        cidx = np.repeat(cyc_idx, s)
        keep = np.isfinite(data[:, K.R_DELTA])
        # keep the valid prefix (a stopped run leaves NaN after the stop)
        if not keep.all():
            stop = int(np.argmin(keep))
            data, phase, cidx = data[:stop], phase[:stop], cidx[:stop]
    else:
        data = np.zeros((0, K.NRV))
        phase = np.zeros(0)
        cidx = np.zeros(0, dtype=np.int64)
    time = (cidx + phase) * tc
    nev = int(o[K.O_EVENTS])
    ev = evr[k, : min(nev, batch.event_capacity)]
    events = np.column_stack([ev[:, 0] * tc + ev[:, 1], ev[:, 2], ev[:, 3], ev[:, 4]])
    ncol = min(batch.cycles, ncyc + (1 if stopped else 0))
    return Trajectory(
        pair=pair,
        model=model,
        solver=solver,
        status=status,
        failure=_failure(status, int(o[K.O_FAIL])),
        message=_message(status, o, batch, k, ncyc),
        cycles=ncyc,
        time=time,
        phase=phase,
        delta=data[:, K.R_DELTA].copy(),
        delta_dot=data[:, K.R_DELTA_DOT].copy(),
        rigid_velocity=data[:, K.R_U].copy(),
        rigid_extra=data[:, K.R_EXTRA].copy(),
        mu=data[:, K.R_MU0 : K.R_MU1 + 1].copy(),
        cycle_max=cmax[k, :ncol].copy(),
        cycle_min=cmin[k, :ncol].copy(),
        events=events,
        n_events=nev,
        steps=int(o[K.O_STEPS]),
        rhs_evaluations=int(o[K.O_EVALS]),
        rejected_steps=int(o[K.O_REJECTS]),
        period=int(o[K.O_PERIOD]),
        samples_per_cycle=s,
        final_state=xf[k].copy(),
        settings=settings,
    )
