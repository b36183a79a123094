"""Run-up / run-down frequency responses (geardyn.frequency_response) and whole-state
starts of simulate (``initial=`` a Trajectory.final_state).

References: for the linear mesh and the LTV model, the exact periodic response of the
linear time-varying system (geardyn.periodic_many / periodic_response: closed-form
segment propagators, docs/conventions.md §8), which a damped run reaches whatever its
start; for the continuation, separate geardyn.simulate runs started from the recorded end
states; for the whole-state start, one uninterrupted run (RK4 takes the same steps in
every cycle, so a run split in two at a cycle boundary gives the same numbers, bit for
bit).
"""

from __future__ import annotations

import _thread
import json
import math
import threading
import time

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import geardyn as gd
from geardyn import datasets, friction, plots
from geardyn.solvers import RK4, DoPri5

BASE = gd.GearPair.vaishya_singh_2001()
#: the damped baseline: every speed below about 20 000 rpm is stable at zeta = 0.05 (the
#: period-doubling zones close at zeta = 0.027 and 0.082, the latter near 2 f_n, above it)
DAMPED = BASE.replace(damping_ratio=0.05)
#: across the super-harmonic bands and the primary resonance (f_n = 5.6 kHz, 13 440 rpm)
SPEEDS = np.linspace(3000.0, 16000.0, 27)
CYCLES = 200
SMOOTH = DAMPED.replace(speed_rpm=6000.0, friction=friction.Arctan(mu0=0.1, v0=0.01))


@pytest.fixture(scope="module")
def linear():
    """Run-up and run-down of the damped linear mesh, LTV model (default solver)."""
    return gd.frequency_response(DAMPED, speed_rpm=SPEEDS, model="ltv", cycles=CYCLES)


@pytest.fixture(scope="module")
def exact():
    return gd.periodic_many([DAMPED.replace(speed_rpm=s) for s in SPEEDS])


# ------------------------------------------------------------- simulate(initial=state)
@pytest.mark.parametrize("rigid_body", ["project", "ground", "filter"])
def test_a_run_continued_from_its_final_state_is_the_uninterrupted_run(rigid_body):
    whole = gd.simulate(SMOOTH, rigid_body=rigid_body, cycles=60, solver=RK4())
    first = gd.simulate(SMOOTH, rigid_body=rigid_body, cycles=35, solver=RK4())
    rest = gd.simulate(SMOOTH, rigid_body=rigid_body, cycles=25, solver=RK4(),
                       initial=first.final_state)  # fmt: skip
    n = {"project": 2, "ground": 4, "filter": 3 + 4}[rigid_body]
    assert whole.final_state.size == first.final_state.size == n
    np.testing.assert_array_equal(rest.final_state, whole.final_state)
    np.testing.assert_array_equal(rest.cycle_max, whole.cycle_max[35:])
    np.testing.assert_array_equal(rest.delta, whole.delta)
    # the same start as a list, and as one row per pair of simulate_many
    again = gd.simulate(SMOOTH, rigid_body=rigid_body, cycles=25, solver=RK4(),
                        initial=[float(v) for v in first.final_state])  # fmt: skip
    np.testing.assert_array_equal(again.final_state, whole.final_state)
    many = gd.simulate_many([SMOOTH, SMOOTH.replace(speed_rpm=7000.0)], rigid_body=rigid_body,
                            cycles=25, solver=RK4(),
                            initial=np.stack([first.final_state, first.final_state]))  # fmt: skip
    np.testing.assert_array_equal(many[0].final_state, whole.final_state)


def test_two_numbers_still_start_only_delta_and_its_rate():
    """(delta0, delta_dot0) for a model with more states: filter states at zero, the
    ground spring at its mean twist, as before; a whole state is taken as it is."""
    first = gd.simulate(SMOOTH, rigid_body="ground", cycles=30, solver=RK4())
    x = first.final_state
    two = gd.simulate(SMOOTH, rigid_body="ground", cycles=1, solver=RK4(), initial=x[:2])
    full = gd.simulate(SMOOTH, rigid_body="ground", cycles=1, solver=RK4(), initial=x)
    assert not np.array_equal(two.final_state, full.final_state)  # s, s' differ at the start
    ltv = gd.simulate(SMOOTH, model="ltv", cycles=1, solver=RK4(), initial=(x[0], x[1]))
    assert ltv.status == "ok"


@pytest.mark.parametrize(
    "kwargs, initial, match",
    [
        ({"rigid_body": "ground"}, [1e-5, 0.0, 0.0], r"^initial = .*4 numbers.*3 numbers given"),
        ({"model": "ltv"}, [1e-5, 0.0, 0.0, 0.0], r"^initial = .*the model has 2 states"),
        ({"rigid_body": "filter"}, np.zeros(4), r"^initial = .*state vector of the model \(7"),
        ({"rigid_body": "ground"}, [1e-5, float("nan"), 0.0, 0.0], r"^initial\[1\] = nan"),
        ({}, "rest", r"^initial = 'rest'"),
        ({}, 3.0, r"^initial = 3.0"),
    ],
)
def test_a_start_of_the_wrong_length_is_a_parameter_error_naming_initial(kwargs, initial, match):
    with pytest.raises(gd.ParameterError, match=match):
        gd.simulate(SMOOTH, cycles=1, initial=initial, **kwargs)


def test_per_pair_starts_are_checked_one_by_one():
    pairs = [SMOOTH, SMOOTH]
    with pytest.raises(gd.ParameterError, match=r"^initial\[1\] = .*4 numbers\)"):
        gd.simulate_many(pairs, rigid_body="ground", cycles=1,
                         initial=[[1e-5, 0.0, 0.0, 0.0], [1e-5, 0.0, 0.0]])  # fmt: skip
    with pytest.raises(gd.ParameterError, match=r"one of those per pair \(2\)"):
        gd.simulate_many(pairs, cycles=1, initial=[[1e-5, 0.0]] * 3)


# ------------------------------------------------------------- against the exact LTV
def test_each_point_of_a_linear_run_up_is_the_exact_periodic_response(linear, exact):
    """Damped linear mesh: every run settles on the one periodic response of its speed.
    The tolerance: the integration error (DoPri5, rtol 1e-8: ~1e-7 measured) plus what is
    left of a transient after the cycles run, exp(-zeta omega_n t) with t the run minus
    the cycles of the peak-to-peak, at the fastest mesh frequency (fewest periods of f_n
    per cycle)."""
    assert (exact.status == "ok").all()
    fn, fm = DAMPED.natural_frequency_hz, DAMPED.replace(speed_rpm=SPEEDS[-1]).mesh_frequency_hz
    p2p_cycles = json.loads(linear.attrs["settings_json"])["p2p_cycles"]
    transient = math.exp(-2.0 * math.pi * 0.05 * fn / fm * (CYCLES - p2p_cycles))
    tol = 1e-6 + transient
    assert transient < 1e-12
    for d in ("up", "down"):
        sub = linear.sel(direction=d)
        assert (datasets.decode(sub["status"]) == "ok").all()
        np.testing.assert_allclose(sub["peak_to_peak"].values, exact.peak_to_peak, rtol=tol)
        # the extrema to the same tolerance in units of the peak-to-peak (delta_min can
        # be near zero)
        scale = tol * exact.peak_to_peak
        assert (np.abs(sub["delta_max"].values - exact.delta_max) <= scale).all()
        assert (np.abs(sub["delta_min"].values - exact.delta_min) <= scale).all()
        np.testing.assert_allclose(sub["mesh_frequency_hz"].values, exact.mesh_frequency_hz)


@pytest.mark.parametrize("speed", [5000.0, 13500.0])
def test_mean_and_rms_are_those_of_the_exact_periodic_response(linear, speed):
    r = gd.periodic_response(DAMPED.replace(speed_rpm=speed))
    rms = float(np.sqrt(np.mean((r.delta - r.mean) ** 2)))  # 512 samples of one cycle
    for d in ("up", "down"):
        sub = linear.sel(direction=d, speed_rpm=speed)
        assert float(sub["mean"]) == pytest.approx(r.mean, rel=1e-5)
        assert float(sub["rms"]) == pytest.approx(rms, rel=1e-4)


def test_up_and_down_agree_for_the_linear_mesh(linear):
    """A linear system has one periodic response per speed: both sweeps find it, though
    they reach each speed from different states."""
    up, down = (linear["peak_to_peak"].sel(direction=d).values for d in ("up", "down"))
    np.testing.assert_allclose(up, down, rtol=1e-8)
    x_up = linear["initial_state"].sel(direction="up").values
    x_down = linear["initial_state"].sel(direction="down").values
    assert np.abs(x_up - x_down).max() > 1e-7  # different starts (m and m/s)
    # and the jumps of a linear mesh are steep slopes, marked alike in both directions:
    # up from k-1 to k where down goes from k to k-1
    j_up, j_down = (linear["jump"].sel(direction=d).values for d in ("up", "down"))
    assert j_up.any()
    np.testing.assert_array_equal(np.nonzero(j_up)[0] - 1, np.nonzero(j_down)[0])


# ------------------------------------------------------------- continuation
def test_each_speed_starts_from_the_end_state_of_the_previous_one(linear):
    for d in ("up", "down"):
        sub = linear.sel(direction=d)
        order = np.arange(SPEEDS.size) if d == "up" else np.arange(SPEEDS.size)[::-1]
        x0, xf = sub["initial_state"].values, sub["final_state"].values
        starts = datasets.decode(sub["start"])
        assert starts[order[0]] == "static"
        assert (starts[order[1:]] == "previous").all()
        for a, b in zip(order[:-1], order[1:], strict=True):
            np.testing.assert_array_equal(x0[b], xf[a])
        # the first point starts at rest at the static deflection
        first = DAMPED.replace(speed_rpm=float(SPEEDS[order[0]]))
        assert x0[order[0], 0] == pytest.approx(gd.MeshCycle(first).static_deflection(), 1e-14)
        assert x0[order[0], 1] == 0.0


@pytest.mark.parametrize("rigid_body", ["ground", "filter"])
def test_a_point_is_a_simulate_run_from_the_previous_end_state(rigid_body):
    """Independent check of the continuation: each point equals geardyn.simulate from
    the recorded end state of the previous point, bit for bit, whole state included."""
    speeds = [5000.0, 6000.0, 7000.0]
    ds = gd.frequency_response(SMOOTH, speed_rpm=speeds, rigid_body=rigid_body, cycles=20,
                               solver=RK4(), p2p_cycles=3)  # fmt: skip
    names = list(ds["state"].values)
    assert len(names) == {"ground": 4, "filter": 7}[rigid_body]
    assert names[:2] == ["delta", "delta_dot"]
    for d, order in (("up", [0, 1, 2]), ("down", [2, 1, 0])):
        sub = ds.sel(direction=d)
        for a, b in zip(order[:-1], order[1:], strict=True):
            start = sub["final_state"].values[a]
            tr = gd.simulate(SMOOTH.replace(speed_rpm=speeds[b]), rigid_body=rigid_body,
                             cycles=20, solver=RK4(), initial=start)  # fmt: skip
            assert float(sub["peak_to_peak"].values[b]) == tr.peak_to_peak(3)
            np.testing.assert_array_equal(sub["final_state"].values[b], tr.final_state)
            assert int(sub["steps"].values[b]) == tr.steps


def test_one_thread_gives_the_same_numbers_as_two():
    """Both directions as one batch per step (threads=1) or one thread per direction."""
    speeds = np.linspace(6000.0, 9000.0, 6)
    kw = {"speed_rpm": speeds, "cycles": 30, "solver": DoPri5(rtol=1e-6)}
    a = gd.frequency_response(SMOOTH, threads=1, **kw)
    b = gd.frequency_response(SMOOTH, **kw)
    xr.testing.assert_identical(a.drop_attrs(), b.drop_attrs())


def test_a_diverged_point_is_recorded_and_the_next_speed_restarts_from_static():
    """A divergence threshold below the resonant response makes the point at 13 400 rpm
    diverge; the next speed of each sweep starts from its static start."""
    speeds = [8000.0, 13400.0, 16000.0]
    ds = gd.frequency_response(DAMPED, speed_rpm=speeds, model="ltv", cycles=100,
                               divergence=25e-6)  # fmt: skip
    for d in ("up", "down"):
        sub = ds.sel(direction=d)
        assert list(datasets.decode(sub["status"])) == ["ok", "diverged", "ok"]
        assert (
            list(datasets.decode(sub["start"]))
            == ["static", "previous", "static"][:: 1 if d == "up" else -1]
        )
        assert np.isnan(sub["peak_to_peak"].values[1]) and np.isnan(sub["rms"].values[1])
        assert np.isfinite(sub["growth_per_cycle"].values[1])
        after = 2 if d == "up" else 0
        static = gd.MeshCycle(DAMPED.replace(speed_rpm=speeds[after])).static_deflection()
        assert sub["initial_state"].values[after, 0] == pytest.approx(static, rel=1e-14)
        # not a jump: a point without a number has no neighbour to jump from or to
        assert not sub["jump"].values.any()
    messages = json.loads(ds.attrs["messages_json"])
    assert messages["up"]["13400"].startswith("diverged: diverged in cycle")


def test_one_direction_and_unsorted_speeds():
    ds = gd.frequency_response(DAMPED, speed_rpm=[9000.0, 5000.0, 7000.0], direction="down",
                               model="ltv", cycles=20)  # fmt: skip
    assert list(ds["direction"].values) == ["down"]
    assert list(ds["speed_rpm"].values) == [5000.0, 7000.0, 9000.0]
    assert list(datasets.decode(ds["start"].sel(direction="down"))) == [
        "previous", "previous", "static"
    ]  # fmt: skip


# ------------------------------------------------------------- inputs
@pytest.mark.parametrize(
    "changes, match",
    [
        ({"speed_rpm": []}, r"^speed_rpm = \[\]"),
        ({"speed_rpm": 3000.0}, r"^speed_rpm = 3000.0"),
        ({"speed_rpm": "fast"}, r"^speed_rpm = 'fast'"),
        ({"speed_rpm": [3000.0, -1.0]}, r"^speed_rpm\[1\] = -1.0 .*> 0"),
        ({"speed_rpm": [3000.0, float("inf")]}, r"^speed_rpm\[1\] = inf"),
        ({"speed_rpm": [3000.0, 4000.0, 3000.0]}, r"^speed_rpm = .*3000 rpm is given twice"),
        ({"direction": "sideways"}, r"^direction = 'sideways' .*\['up', 'down', 'both'\]"),
        ({"cycles": 0}, r"^cycles = 0"),
        ({"cycles": 20, "p2p_cycles": 21}, r"^p2p_cycles = 21 .*\[1, 20\]"),
        ({"p2p_cycles": 0}, r"^p2p_cycles = 0"),
        ({"record_cycles": 201}, r"^record_cycles = 201 .*\[1, 200\]"),
        ({"jump_threshold": 0.0}, r"^jump_threshold = 0.0 .*> 0"),
        ({"progress": "yes"}, r"^progress = 'yes'"),
        ({"threads": 10_000}, r"^threads = 10000"),
        ({"model": "ltv", "rigid_body": "ground"}, r"rigid_body"),
        ({"model": "linear"}, r"model"),
        ({"solver": "rk4"}, r"^solver = 'rk4'"),
        ({"divergence": -1.0}, r"^divergence = -1.0"),
        ({"speed_rpm": [1e-4, 1.0]}, r"cycles|speed_rpm"),  # a budget out of reach
        ({"speeed": 3000}, r"\(speeed=\.\.\.\)"),
    ],
)
def test_bad_inputs_are_refused_before_any_run(monkeypatch, changes, match):
    from geardyn._engine import response

    def no_run(*args, **kwargs):
        raise AssertionError("a run started")

    monkeypatch.setattr(response, "execute", no_run)
    kwargs = {"speed_rpm": [3000.0, 4000.0], **changes}
    with pytest.raises(gd.ParameterError, match=match):
        gd.frequency_response(DAMPED, **kwargs)


def test_the_pair_must_be_a_gear_pair():
    with pytest.raises(gd.ParameterError, match=r"^pair = "):
        gd.frequency_response([DAMPED], speed_rpm=[3000.0])


# ------------------------------------------------------------- progress, files, plot
def test_progress_bar_on_and_off(capsys):
    kw = {"speed_rpm": [5000.0, 6000.0, 7000.0], "model": "ltv", "cycles": 10}
    quiet = gd.frequency_response(DAMPED, **kw)
    out = capsys.readouterr()
    assert out.err == "" and out.out == ""
    shown = gd.frequency_response(DAMPED, progress=True, **kw)
    err = capsys.readouterr().err
    assert "frequency response" in err and "6/6" in err
    xr.testing.assert_identical(quiet.drop_attrs(), shown.drop_attrs())


def test_netcdf_roundtrip(linear, tmp_path):
    path = tmp_path / "frf.nc"
    linear.to_netcdf(path, engine="scipy")
    with xr.open_dataset(path, engine="scipy") as back:
        back = back.load()
    for name in ("peak_to_peak", "rms", "mean", "delta_max", "delta_min", "initial_state",
                 "final_state", "growth_per_cycle", "cycles_run", "steps", "jump"):  # fmt: skip
        np.testing.assert_array_equal(back[name].values, linear[name].values)
    for name in ("status", "reason", "start"):
        np.testing.assert_array_equal(datasets.decode(back[name]), datasets.decode(linear[name]))
    assert list(back["direction"].values) == ["up", "down"]
    assert back.attrs["pair"] == linear.attrs["pair"]
    assert gd.GearPair.from_dict(json.loads(back.attrs["pair"])) == DAMPED
    assert json.loads(back.attrs["jumps_json"]) == json.loads(linear.attrs["jumps_json"])
    for name, var in {**back.data_vars, **back.coords}.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert back.attrs["geardyn_version"] and back.attrs["title"]
    # the plot reads the reloaded file as the dataset itself
    assert isinstance(plots.frequency_response_plot(back), Figure)


def test_jumps_follow_the_threshold(linear):
    jumps = json.loads(linear.attrs["jumps_json"])
    for d in ("up", "down"):
        marked = np.nonzero(linear["jump"].sel(direction=d).values)[0]
        assert [SPEEDS[i] for i in marked] == sorted(j[1] for j in jumps[d])
        for _, _, pa, pb in jumps[d]:
            assert max(pa, pb) > 1.5 * min(pa, pb)  # the default threshold, 0.5
    strict = gd.frequency_response(DAMPED, speed_rpm=SPEEDS[:8], model="ltv", cycles=CYCLES,
                                   jump_threshold=100.0)  # fmt: skip
    assert not strict["jump"].values.any()


def test_plot_draws_both_directions_jumps_and_the_reference(linear, exact):
    fig = Figure()
    ax = fig.subplots()
    out = plots.frequency_response_plot(linear, reference=exact, ax=ax)
    assert out is fig
    labels = [line.get_label() for line in ax.lines]
    for text in ("run-up", "run-down", "jump (run-up)", "jump (run-down)",
                 "linear mesh, exact LTV periodic response"):  # fmt: skip
        assert text in labels, labels
    styles = {line.get_label(): line.get_linestyle() for line in ax.lines}
    assert styles["run-up"] != styles["run-down"]
    assert "kHz" in ax.get_xlabel() and "\\mu" in ax.get_ylabel()
    # the up curve is drawn in um at the mesh frequency in kHz
    up = next(line for line in ax.lines if line.get_label() == "run-up")
    np.testing.assert_allclose(up.get_xdata(), linear["mesh_frequency_hz"].values * 1e-3)
    np.testing.assert_allclose(
        up.get_ydata(), linear["peak_to_peak"].sel(direction="up").values * 1e6
    )
    fig2 = plots.frequency_response_plot(linear, x="speed_rpm", reference=linear, log=True,
                                         variable="rms")  # fmt: skip
    assert "rpm" in fig2.axes[0].get_xlabel()
    ref = next(line for line in fig2.axes[0].lines if line.get_label() == "reference")
    np.testing.assert_allclose(ref.get_xdata(), SPEEDS)


def test_plot_marks_points_without_a_number():
    ds = gd.frequency_response(DAMPED, speed_rpm=[8000.0, 13400.0, 16000.0], model="ltv",
                               cycles=50, divergence=25e-6)  # fmt: skip
    ax = plots.frequency_response_plot(ds).axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert "diverged (run-up)" in labels and "diverged (run-down)" in labels


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda ds: plots.frequency_response_plot(xr.Dataset()), r"frequency_response_plot\(ds\)"),
        (lambda ds: plots.frequency_response_plot(ds, x="time"), r"frequency_response_plot\(x\)"),
        (lambda ds: plots.frequency_response_plot(ds, variable="mu"), r"\(variable\)"),
        (lambda ds: plots.frequency_response_plot(ds, reference=[1.0]), r"\(reference\)"),
    ],
)
def test_plot_bad_inputs(linear, call, match):
    with pytest.raises(gd.ParameterError, match=match):
        call(linear)


def test_plot_reference_periodic_batch_has_no_rms(linear, exact):
    with pytest.raises(gd.ParameterError, match=r"reference.*rms"):
        plots.frequency_response_plot(linear, reference=exact, variable="rms")


# ------------------------------------------------------------- Ctrl-C
@pytest.mark.parametrize("threads", [1, None])
def test_an_interrupt_stops_a_frequency_response(threads):
    """interrupt_main (what a SIGINT does) during slow points: KeyboardInterrupt within a
    poll period or so, then normal runs. threads=1: both directions as one batch (a
    kernel run from the main thread); by default (after a parallel run in the process,
    with a threading layer that accepts two kernels at once) one worker thread per
    direction."""
    gd.simulate_many([DAMPED] * 2, model="ltv", cycles=2)  # a parallel run: layer known
    slow = [0.5, 0.6, 0.7]  # ~1e6 DoPri5 steps per mesh cycle: a minute per point
    seen = []

    def interrupt():
        seen.extend(t.name for t in threading.enumerate())
        _thread.interrupt_main()

    timer = threading.Timer(1.5, interrupt)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        gd.frequency_response(BASE, speed_rpm=slow, cycles=50, threads=threads)
    took = time.perf_counter() - t0
    timer.join()
    assert took < 1.5 + 20.0
    workers = [name for name in seen if name.startswith("geardyn-frf")]
    from geardyn._engine.run import threadsafe_parallel

    assert len(workers) == (2 if threads is None and threadsafe_parallel() else 0)
    assert not [t for t in threading.enumerate() if t.name.startswith("geardyn-frf")]
    ds = gd.frequency_response(DAMPED, speed_rpm=[5000.0, 6000.0], model="ltv", cycles=5)
    assert (datasets.decode(ds["reason"]) == "none").all()
