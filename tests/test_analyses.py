"""Sweep analyses: the time-integration starts ("static", "periodic", "shooting").

References: the exact periodic LTV solution (geardyn.periodic_many, closed form per
segment, tested in test_floquet.py against Meissner's equation and matrix exponentials)
and long plain runs from rest, which every accelerated start must reproduce.
"""

import numpy as np
import pytest

import geardyn
from geardyn import analyses
from geardyn.solvers import DoPri5, Record, SteadyState


def _tol(rtol, steady_rtol):
    """The solver and steady-state options of a tolerance study."""
    return {
        "solver": DoPri5(rtol=rtol),
        "steady_state": SteadyState(rtol=steady_rtol, max_period=2),
    }


@pytest.fixture(scope="module")
def pairs():
    base = geardyn.GearPair.vaishya_singh_2001()
    # stable points from low speed to near the primary resonance, and one in the
    # 2 f_n / 3 period-doubling zone (Floquet-unstable)
    return [
        base.replace(contact_ratio=g, speed_rpm=r)
        for g, r in ((1.2, 1500.0), (1.5, 6000.0), (1.8, 12000.0), (1.1, 8150.0))
    ]


def test_periodic_state_is_a_fixed_point_of_the_integrator(pairs):
    """One integrated cycle from PeriodicBatch.initial_state returns to it (1e-7)."""
    pb = geardyn.periodic_many(pairs[:3])
    runs = geardyn.simulate_many(
        pairs[:3],
        model="ltv",
        cycles=1,
        solver=DoPri5(rtol=1e-10),
        initial=[tuple(x) for x in pb.initial_state],
        record=Record(samples_per_cycle=0),
    )
    for x0, tr, p2p in zip(pb.initial_state, runs, pb.peak_to_peak, strict=True):
        scale = np.array([p2p, p2p * 2 * np.pi * tr.pair.natural_frequency_hz])
        assert np.all(np.abs(tr.final_state[:2] - x0) <= 1e-7 * scale)
        assert tr.peak_to_peak(1) == pytest.approx(p2p, rel=1e-7)


@pytest.mark.parametrize("model", ["ltv", "nltv"])
def test_accelerated_starts_reach_the_same_steady_state(pairs, model):
    """'periodic' and 'shooting' give the p2p of a plain run from rest, in fewer cycles."""
    cls = analyses.LTV if model == "ltv" else analyses.NLTV
    ref = cls(cycles=2000, **_tol(1e-9, 1e-9)).compute(pairs)
    sfx = model
    for initial in ("periodic", "shooting"):
        got = cls(cycles=300, initial=initial, **_tol(1e-9, 1e-8)).compute(pairs)
        assert list(got[f"status_{sfx}"]) == list(ref[f"status_{sfx}"])
        ok = ref[f"status_{sfx}"] == "ok"
        np.testing.assert_allclose(got[f"p2p_{sfx}"][ok], ref[f"p2p_{sfx}"][ok], rtol=2e-6)
        assert np.all(got[f"cycles_{sfx}"][ok] <= ref[f"cycles_{sfx}"][ok])
    # the unstable point starts from rest, as a plain run, and diverges
    assert ref[f"status_{sfx}"][3] == "diverged"


def test_shooting_cuts_the_cycles_of_a_lightly_damped_point(pairs):
    """Near resonance with zeta = 0.01 a run from rest needs >100 cycles; shooting ~10."""
    p = [pairs[2]]
    plain = analyses.NLTV(cycles=600, **_tol(1e-9, 1e-8)).compute(p)
    shot = analyses.NLTV(cycles=600, initial="shooting", **_tol(1e-9, 1e-8)).compute(p)
    assert plain["cycles_nltv"][0] > 100
    assert shot["cycles_nltv"][0] <= 15
    assert shot["p2p_nltv"][0] == pytest.approx(plain["p2p_nltv"][0], rel=2e-6)


@pytest.mark.parametrize(
    ("build", "pattern"),
    [
        (lambda: analyses.LTV(initial="rest"), r"LTV.initial"),
        (lambda: analyses.NLTV(initial="shooting", steady_state=False), r"NLTV.initial"),
        (lambda: analyses.NLTV(initial="shooting", rigid_body="filter"), r"NLTV.initial"),
        (lambda: analyses.NLTV(solver="euler"), r"NLTV.solver"),
        (lambda: analyses.LTV(cycles=0), r"LTV.cycles"),
    ],
)
def test_bad_settings(build, pattern):
    with pytest.raises(geardyn.ParameterError, match=pattern):
        build()


# -- method objects: the analyses take the option objects of geardyn.simulate ----------


def test_time_analyses_take_the_solver_objects_of_simulate(pairs):
    """analyses.NLTV(solver=RK4(...)) integrates exactly as simulate_many with that solver."""
    from geardyn.solvers import RK4

    solver, steady = RK4(steps_per_cycle=64), SteadyState(rtol=1e-7, max_period=2)
    got = analyses.NLTV(cycles=200, solver=solver, steady_state=steady).compute(pairs[:2])
    rec = Record(samples_per_cycle=0)
    ref = geardyn.simulate_many(
        pairs[:2], model="nltv", cycles=200, solver=solver, steady_state=steady, record=rec
    )
    assert list(got["p2p_nltv"]) == [t.peak_to_peak(cycles=2) for t in ref]
    assert list(got["status_nltv"]) == [str(t.status) for t in ref]


@pytest.mark.parametrize(
    ("given", "expect"),
    [
        ({"solver": "rk4"}, {"solver": "RK4()"}),
        ({"solver": {"name": "dopri5", "rtol": 1e-8}}, {"solver": "DoPri5(rtol=1e-08)"}),
        ({"steady_state": False}, {"steady_state": None}),
        ({"steady_state": True}, {"steady_state": SteadyState(rtol=1e-6, max_period=2)}),
        ({"steady_state": {"rtol": 1e-7}}, {"steady_state": SteadyState(rtol=1e-7)}),
        ({"rigid_body": {"name": "filter", "order": 2}}, {"rigid_body": "Filter(order=2)"}),
    ],
)
def test_sweep_file_forms_give_the_option_objects(given, expect):
    """Names and tables (as in a sweep file) become the same objects simulate takes."""
    from geardyn import models, solvers

    a = analyses.by_name("nltv", **given)
    env = {**vars(solvers), **vars(models)}
    for key, value in expect.items():
        want = eval(value, env) if isinstance(value, str) else value  # noqa: S307
        assert getattr(a, key) == want


@pytest.mark.parametrize(
    ("settings", "pattern"),
    [
        ({"solver": {"name": "dopri5", "rtoll": 1e-8}}, r"NLTV\.solver\.rtoll"),
        ({"solver": {"name": "euler"}}, r"NLTV\.solver"),
        ({"steady_state": {"consecutive": 0}}, r"NLTV\.steady_state\.consecutive"),
        ({"steady_state": "yes"}, r"NLTV\.steady_state"),
        ({"rigid_body": "spring"}, r"NLTV\.rigid_body"),
        ({"rtol": 1e-6}, r"settings\.nltv\.rtol"),
    ],
)
def test_bad_option_tables_name_the_field(settings, pattern):
    with pytest.raises(geardyn.ParameterError, match=pattern):
        analyses.by_name("nltv", **settings)


def test_settings_record_the_solver_by_name():
    s = analyses.LTV(solver="rk4").settings()
    assert s["solver"]["name"] == "rk4"
    assert s["steady_state"]["rtol"] == 1e-6


def test_l_delta_is_derived_only_with_both_models():
    """L_delta = 20 log10(p2p_ltv / p2p_nltv) where both runs are 'ok'; +inf where the LTV
    run diverged and the NLTV run is 'ok' (whatever p2p_ltv holds: it is NaN there);
    NaN where the NLTV run is not 'ok' or the LTV run failed or did not converge."""
    assert analyses.derived_for(["p2p_ltv", "status_ltv"]) == []
    (ld,) = analyses.derived_for(["p2p_ltv", "p2p_nltv", "status_ltv", "status_nltv"])
    vals = {
        "p2p_ltv": np.array([10.0, np.nan, np.nan, 10.0, 10.0, np.nan]),
        "p2p_nltv": np.array([1.0, 1.0, 1.0, 1.0, 1.0, np.nan]),
        "status_ltv": np.array(
            ["ok", "diverged", "failed", "ok", "not_converged", "diverged"], dtype=object
        ),
        "status_nltv": np.array(
            ["ok", "ok", "ok", "not_converged", "ok", "diverged"], dtype=object
        ),
    }
    got = ld.derive(vals)["L_delta"]
    np.testing.assert_array_equal(got[:2], [20.0, np.inf])
    assert np.isnan(got[2:]).all()
