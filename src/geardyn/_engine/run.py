"""Batch runner: pack, call the compiled kernel, unpack into Trajectory objects (private).

Interrupting a run (Ctrl-C)
    Python runs signal handlers in the main thread only, between bytecodes: while the
    main thread is inside a compiled kernel, a SIGINT waits until the kernel returns. So a
    kernel called from the main thread (:func:`call_kernel`) runs in a helper thread
    ("geardyn-kernel") while the main thread waits for it, a quarter of a second at a
    time: a SIGINT raises KeyboardInterrupt in the waiting main thread (whatever SIGINT
    handler is installed: one that does not raise lets the run go on). The kernel reads an
    abort flag (an int64 array of one) every :data:`~geardyn._engine.kernels.ABORT_EVERY`
    steps; any exception that leaves the wait sets it, the main thread waits until the
    kernel has stopped (a second Ctrl-C leaves it to stop on its own), and the exception
    propagates.

    The flag belongs to an :func:`interruptible` section (a new flag per outermost
    section of a thread). Work the section hands to other threads through :func:`carry`
    (the two halves of a large batch, the blocks of a sweep) runs its kernels in those
    threads under the same flag: when the section is left by an exception the flag is
    set, those kernels stop and raise KeyboardInterrupt in their thread, and the thread
    pool's exit does not wait for whole blocks. A kernel called outside any section of its
    thread (a thread of the user's own) gets a flag that nothing sets. Nothing changes
    for a run that is not interrupted: the flag is only read.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from .._model.pair import GearPair
from ..codes import FailureCode
from ..status import Status
from . import kernels as K
from .pack import Batch, pack
from .spec import RunSpec
from .trajectory import Trajectory, still_growing

#: what went wrong and what to do, per failure (the step budget has its own message)
_FAIL = {
    FailureCode.STEP_UNDERFLOW: "the adaptive step fell below 1e-14 t_c; loosen "
    "DoPri5(rtol=..., atol=...) or use RK4(), and report it if that does not help",
    FailureCode.EVENT_STORM: "more than 64 friction events within one step (chattering); "
    "a smooth law (friction.Arctan) avoids it; please report it",
    FailureCode.NON_FINITE: "non-finite numbers; please report it",
    FailureCode.INTERRUPTED: "interrupted",
}

#: seconds the main thread waits for a kernel between two looks at pending signals
_POLL = 0.25
_local = threading.local()  # .stack: the abort flags of the thread's sections (innermost last)
_pool_state: tuple[int, ThreadPoolExecutor] | None = None  # (pid, the kernel thread)


def _main() -> bool:
    return threading.current_thread() is threading.main_thread()


def _stack() -> list[np.ndarray]:
    if not hasattr(_local, "stack"):
        _local.stack = []
    return _local.stack


def current_flag() -> np.ndarray:
    """The abort flag the calling thread's kernels read: its innermost section's (or the
    one :func:`carry` gave it), else a new one that nothing sets."""
    stack = _stack()
    return stack[-1] if stack else np.zeros(1, dtype=np.int64)


@contextlib.contextmanager
def _under(flag: np.ndarray) -> Iterator[np.ndarray]:
    stack = _stack()
    stack.append(flag)
    try:
        yield flag
    finally:
        # every entry of a thread's stack is one flag (sections nest, a carried function
        # runs in a thread of its own), so the order in which sections end (a generator
        # closed late) does not matter
        stack.pop()


@contextlib.contextmanager
def interruptible() -> Iterator[np.ndarray]:
    """A section whose kernels, in this thread or handed to others, stop if it raises.

    The outermost section of a thread gets a new abort flag (yielded; nested sections
    share it). An exception that leaves a section (KeyboardInterrupt from Ctrl-C, or any
    error) sets it, so that the kernels it runs in other threads through :func:`carry`
    stop within a few thousand steps and raise KeyboardInterrupt there.
    """
    with _under(current_flag()) as flag:
        try:
            yield flag
        except BaseException:
            flag[0] = 1
            raise


def carry(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` wrapped to run (in a worker thread) under the calling thread's abort flag.

    Call it inside an :func:`interruptible` section, whose flag the workers then read.
    """
    flag = current_flag()

    @functools.wraps(fn)
    def wrapped(*args: Any, **kwargs: Any) -> Any:
        with _under(flag):
            return fn(*args, **kwargs)

    return wrapped


def _kernel_thread() -> ThreadPoolExecutor:
    """The helper thread that runs the main thread's kernels (a new one after a fork)."""
    global _pool_state
    if _pool_state is None or _pool_state[0] != os.getpid():
        pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="geardyn-kernel")
        _pool_state = (os.getpid(), pool)
    return _pool_state[1]


def _run_kernel(scheme: int, arrays: tuple[np.ndarray, ...], threads: int | None,
                flag: np.ndarray) -> None:  # fmt: skip
    with _threads(threads):
        K.run_batch(scheme, *arrays, flag)


def _interrupted() -> KeyboardInterrupt:
    return KeyboardInterrupt("geardyn: the run was interrupted in the main thread")


def call_kernel(scheme: int, arrays: tuple[np.ndarray, ...], threads: int | None) -> None:
    """``K.run_batch(scheme, *arrays, flag)``, stoppable by Ctrl-C (see the module docstring).

    Parameters
    ----------
    scheme : int
        :class:`geardyn.codes.Scheme` of the batch.
    arrays : tuple of ndarray
        The batch arrays (P ... X0) and the outputs (OI ... XF), in the kernel's order.
    threads : int or None
        numba threads for the call (None: the calling thread's setting).

    Raises
    ------
    KeyboardInterrupt
        If the run was interrupted; every trajectory of the kernel has stopped by then.
    """
    if not _main():
        flag = current_flag()
        if flag[0]:  # the section was left: do not start
            raise _interrupted()
        _run_kernel(scheme, arrays, threads, flag)
        if flag[0]:
            raise _interrupted()
        return
    import numba

    # numba's thread count is per thread: the helper thread takes the caller's
    n = numba.get_num_threads() if threads is None else threads
    with interruptible() as flag:
        try:
            fut = _kernel_thread().submit(_run_kernel, scheme, arrays, n, flag)
        except RuntimeError:  # the interpreter is shutting down: no new threads
            _run_kernel(scheme, arrays, threads, flag)
            return
        try:
            while True:
                try:
                    fut.result(timeout=_POLL)
                    return
                except concurrent.futures.TimeoutError:
                    continue
        except BaseException:
            if not fut.done():  # interrupted while waiting: stop the kernel, then raise
                flag[0] = 1
                concurrent.futures.wait([fut])
            raise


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
    initial: Sequence[Sequence[float]] | None,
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

        # an interrupt (or error) in the main thread stops both halves before the pool waits
        with (
            ThreadPoolExecutor(max_workers=2, thread_name_prefix="geardyn-half") as ex,
            interruptible(),
        ):
            parts = list(ex.map(carry(half), halves))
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
    outputs = batch.outputs()
    oi, cmax, cmin, rec, evr, ccon, xf = outputs
    # the scheme as an int: numba compiles the kernel for int64
    call_kernel(int(spec.solver.scheme), batch.arrays() + outputs, threads)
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
            ccon,
            xf,
            # the threshold this run used, m (the default is per pair)
            {**settings, "divergence": float(batch.P[k, K.P_DIV])},
        )  # fmt: skip
        for k in range(len(pairs))
    ]


def _message(status: Status, oi: np.ndarray, batch: Batch, k: int, ncyc: int, solver) -> str:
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
    code = int(oi[K.O_FAIL])
    if code == FailureCode.STEP_BUDGET:
        budget = int(batch.IP[k, K.Q_MAXSTEPS])
        whose = "DoPri5.max_steps" if getattr(solver, "max_steps", None) else "the default"
        took = int(oi[K.O_STEPS]) / (ncyc + 1)
        return (
            f"failed in cycle {ncyc + 1}: DoPri5 used up its step budget of {budget} steps "
            f"({whose}; about {took:.2g} steps per mesh cycle taken, "
            f"{batch.steps_per_cycle[k]:.2g} expected); run fewer cycles or at a higher "
            "speed_rpm (the steps per mesh cycle grow like f_n / f_mesh), or give "
            "DoPri5(max_steps=...) a larger budget"
        )
    detail = _FAIL.get(code, "unknown failure; please report it")
    return f"failed in cycle {ncyc + 1}: {detail}"


def _growing(growth: float, k: int, ncyc: int, p2p: float) -> str:
    """What the growth test measured (trajectory.still_growing), for the message."""
    return (
        f"still growing by a factor {growth:.4g} per cycle over the last {k} cycles after "
        f"{ncyc} cycles (peak-to-peak {p2p:.3g} m in the last cycle): not settled -- a "
        "transient still building up, or a parametric instability (geardyn.floquet(pair) "
        "gives the LTV multipliers; a longer run settles or diverges)"
    )


def _failure(status: Status, code: int) -> FailureCode:
    """Why a run failed (NONE unless it did; UNSPECIFIED for a code the kernel should not
    give)."""
    if status != Status.FAILED:
        return FailureCode.NONE
    known = code == FailureCode.STEP_BUDGET or code in _FAIL  # the budget has its own message
    return FailureCode(code) if known else FailureCode.UNSPECIFIED


def _unpack(
    k, pair, model, solver, batch, oi, cmax, cmin, rec, evr, ccon, xf, settings
) -> Trajectory:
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
    hi, lo = cmax[k, :ncol].copy(), cmin[k, :ncol].copy()
    if pair.backlash is not None:
        sep = ccon[k, :ncol, K.K_APART] / tc
        impacts = ccon[k, :ncol, K.K_DRIVE : K.K_BACK + 1].astype(np.int64)
    else:  # the linear mesh never separates
        sep = np.zeros(ncol)
        impacts = np.zeros((ncol, 2), dtype=np.int64)
    message = _message(status, o, batch, k, ncyc, solver)
    period = int(o[K.O_PERIOD])
    # "ok" only for a response that is not still growing (trajectory.still_growing); a
    # run whose steady-state test did not pass says so too if it is still growing
    growing = None
    if status in (Status.OK, Status.NOT_CONVERGED):
        growing = still_growing(hi, lo, ncyc)
    if growing is not None:
        p2p = float(hi[ncyc - 1] - lo[ncyc - 1])
        what = _growing(*growing, ncyc, p2p)
        if status == Status.OK:
            message = f"{what}; {Status.NOT_CONVERGED.hint}"
        else:
            message = f"no steady state within {ncyc} cycles: {what}; {Status.NOT_CONVERGED.hint}"
        status, period = Status.NOT_CONVERGED, 0
    return Trajectory(
        pair=pair,
        model=model,
        solver=solver,
        status=status,
        failure=_failure(status, int(o[K.O_FAIL])),
        message=message,
        cycles=ncyc,
        time=time,
        phase=phase,
        delta=data[:, K.R_DELTA].copy(),
        delta_dot=data[:, K.R_DELTA_DOT].copy(),
        rigid_velocity=data[:, K.R_U].copy(),
        rigid_extra=data[:, K.R_EXTRA].copy(),
        mu=data[:, K.R_MU0 : K.R_MU1 + 1].copy(),
        contact=data[:, K.R_CONTACT].astype(np.int8),
        recorded_mesh_force=data[:, K.R_W].copy(),
        cycle_separated=sep,
        cycle_impacts=impacts,
        cycle_max=hi,
        cycle_min=lo,
        events=events,
        n_events=nev,
        steps=int(o[K.O_STEPS]),
        rhs_evaluations=int(o[K.O_EVALS]),
        rejected_steps=int(o[K.O_REJECTS]),
        period=period,
        samples_per_cycle=s,
        final_state=xf[k].copy(),
        settings=settings,
    )
