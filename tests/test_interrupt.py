"""Interruptible work: Ctrl-C stops a compiled run.

The Ctrl-C tests send SIGINT to a subprocess running a run that would take many minutes
and check that it *ended* within a generous bound (:data:`BOUND` s, against >= 5 min
uninterrupted): they tell "interruptible" from "not" without depending on the load of
the machine. The measured latency is printed (``pytest -s``).
"""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import geardyn as gd
from geardyn import codes, solvers
from geardyn._engine import kernels as K
from geardyn._engine import pack as P
from geardyn._engine import run as R
from geardyn._engine.spec import RunSpec
from geardyn.models import make_model
from geardyn.status import Status

BASE = gd.GearPair.vaishya_singh_2001()
#: seconds a run may take to end after SIGINT (measured: well under one)
BOUND = 20.0
#: the slow runs of the Ctrl-C tests: each would take >= 1e9 steps (minutes) uninterrupted
SLOW_RPM = 0.01
#: mode: (solver, cycles, slow points)
SLOW = {
    "simulate": (solvers.DoPri5(), 400, 1),
    "rk4": (solvers.RK4(), 100, 1),
    "many": (solvers.DoPri5(), 20, 64),
    "sweep": (solvers.DoPri5(rtol=1e-6), 400, 3),
}

CHILD = textwrap.dedent(
    """
    import sys, time
    import geardyn as gd
    from geardyn import analyses, solvers

    mode = sys.argv[1]
    pair = gd.GearPair.vaishya_singh_2001()
    slow = pair.replace(speed_rpm={rpm})
    rk4 = mode == "rk4"
    solver = solvers.RK4() if rk4 else solvers.DoPri5(rtol=1e-6 if mode == "sweep" else 1e-8)
    cycles = int(sys.argv[2])
    gd.simulate(pair, cycles=2, solver=solver)  # load (or compile) the kernels first
    gd.simulate_many([pair] * 64, cycles=2, solver=solver)  # and the parallel layer
    print("READY", flush=True)
    t0 = time.perf_counter()
    try:
        if mode in ("simulate", "rk4"):
            gd.simulate(slow, cycles=cycles, solver=solver)
        elif mode == "many":  # 64 points: two halves in two threads
            gd.simulate_many([slow] * 64, cycles=cycles, solver=solver)
        else:  # the first block runs in the main thread, the others in two threads
            nltv = analyses.NLTV(cycles=cycles, solver=solver, steady_state=False)
            gd.sweep(pair, [nltv], chunk_size=1, progress=False,
                     speed_rpm=[1500.0, {rpm}, {rpm}, {rpm}])
    except KeyboardInterrupt:
        print(f"INTERRUPTED after {{time.perf_counter() - t0:.2f}} s", flush=True)
        sys.exit(42)
    print("FINISHED", flush=True)
    """
).format(rpm=SLOW_RPM)


def _env():
    env = dict(os.environ)
    src = str(Path(gd.__file__).resolve().parents[1])
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("mode", list(SLOW))
def test_ctrl_c_stops_a_long_compiled_run(mode):
    solver, cycles, points = SLOW[mode]
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, mode, str(cycles)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    try:
        line = proc.stdout.readline()  # waits for the kernels to load (or compile)
        assert line.strip() == "READY", line + proc.stderr.read()
        time.sleep(3.0)  # well inside the slow run (sweep: its first block is done)
        assert proc.poll() is None, "the run ended before the signal"
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=BOUND)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{mode}: still running {BOUND} s after SIGINT: Ctrl-C is ignored")
        latency = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    print(f"\n{mode}: SIGINT -> exit in {latency:.2f} s ({out.strip()})")
    # the run raised KeyboardInterrupt, which the script caught: no hang, no crash
    assert proc.returncode == 42, (proc.returncode, out, err)
    assert "INTERRUPTED" in out and "FINISHED" not in out
    assert latency < BOUND


def test_an_interrupt_of_the_main_thread_stops_the_kernel_and_the_next_run_works():
    """``_thread.interrupt_main`` (what a SIGINT does) while the main thread waits for a
    long kernel: KeyboardInterrupt within a poll period or so, then a normal run."""
    import _thread

    slow = BASE.replace(speed_rpm=SLOW_RPM)
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        gd.simulate(slow, cycles=400)  # >= 1e9 steps uninterrupted
    took = time.perf_counter() - t0
    timer.join()
    print(f"\ninterrupt_main -> KeyboardInterrupt after {took:.2f} s (timer at 1 s)")
    assert took < 1.0 + BOUND
    # the kernel thread is free and the next run is not affected by the last one's flag
    tr = gd.simulate(BASE, cycles=3)
    assert tr.status is Status.OK and tr.cycles == 3


def _batch(pair, solver, cycles):
    spec = RunSpec(make_model("nltv", None), solver, None, solvers.Record(samples_per_cycle=0),
                   cycles)  # fmt: skip
    return P.pack([pair, pair], spec, None)


def test_the_kernel_stops_every_trajectory_when_its_flag_is_set():
    slow = BASE.replace(speed_rpm=SLOW_RPM)
    for solver in (solvers.RK4(), solvers.DoPri5()):
        batch = _batch(slow, solver, 50)
        # set before the start: no trajectory starts
        out = batch.outputs()
        K.run_batch(int(solver.scheme), *batch.arrays(), *out, np.ones(1, dtype=np.int64))
        assert (out[0][:, K.O_STATUS] == codes.StatusCode.FAILED).all()
        assert (out[0][:, K.O_FAIL] == codes.FailureCode.INTERRUPTED).all()
        assert (out[0][:, K.O_STEPS] == 0).all()
        # set by another thread while the kernel runs: every trajectory stops
        flag = np.zeros(1, dtype=np.int64)
        out = batch.outputs()
        th = threading.Thread(target=K.run_batch,
                              args=(int(solver.scheme), *batch.arrays(), *out, flag))  # fmt: skip
        th.start()
        time.sleep(0.5)
        flag[0] = 1
        th.join(timeout=60.0)
        assert not th.is_alive()
        oi = out[0]
        assert (oi[:, K.O_FAIL] == codes.FailureCode.INTERRUPTED).all()
        assert (oi[:, K.O_STEPS] < 1e8).all()  # far from the 50 cycles of >= 2.9e6 steps each
        assert (oi[:, K.O_STEPS] % K.ABORT_EVERY == 0).all()


def test_a_worker_of_an_interrupted_section_raises_keyboard_interrupt():
    """Kernels a main-thread section hands to a worker stop when the section is left by an
    exception; a thread of the user's own has a flag nobody sets."""
    slow = BASE.replace(speed_rpm=SLOW_RPM)
    spec = RunSpec(make_model("nltv", None), solvers.DoPri5(), None,
                   solvers.Record(samples_per_cycle=0), 50)  # fmt: skip
    result = {}

    def work():
        try:
            R.execute(P.pack([slow], spec, None), [slow], spec, None)
            result["out"] = "finished"
        except KeyboardInterrupt:
            result["out"] = "interrupted"

    class Stop(Exception):
        pass

    with pytest.raises(Stop):
        with R.interruptible():
            th = threading.Thread(target=R.carry(work))
            th.start()
            time.sleep(0.5)
            raise Stop
    th.join(timeout=60.0)
    assert not th.is_alive() and result["out"] == "interrupted"
    with R.interruptible() as flag:  # the next section has a flag of its own
        assert flag[0] == 0
    # a user's thread: its own flag, never set by the main thread
    flags = []
    th = threading.Thread(target=lambda: flags.append(R.current_flag()[0]))
    th.start()
    th.join()
    assert flags == [0]
